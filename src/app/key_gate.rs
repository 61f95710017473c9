//! Keys never carry over from one screen to the next (docs/gui.md): a key that was held or
//! pressed as a screen appeared (a steering tap as the last trial ended) must not answer the
//! survey that follows. Each new screen ignores every key until it has been released and pressed
//! again there, and every key for a grace period after it appears; key repeats never count.
//!
//! The gate filters egui's raw input before any widget sees it, so it holds for text fields and
//! buttons as much as for the study screens' own keys. Operator chords (Ctrl+Shift+letter) pass:
//! they are not keys a participant presses by accident.

use std::collections::BTreeSet;

/// Seconds a new screen ignores every key.
pub const KEY_GRACE_S: f64 = 0.4;

#[derive(Clone, Debug, Default)]
pub struct KeyGate {
    /// Keys down now, as far as the window has told us.
    held: BTreeSet<egui::Key>,
    /// Keys that must be released before they count on this screen.
    stale: BTreeSet<egui::Key>,
    /// When the screen on display appeared.
    since: f64,
}

impl KeyGate {
    /// A new screen appeared at `now`: what is held now must be released first.
    pub fn new_screen(&mut self, now: f64) {
        self.stale = self.held.clone();
        self.since = now;
    }

    /// Drops this frame's key events (and the text they type) that must not count at `now`.
    pub fn filter(&mut self, events: &mut Vec<egui::Event>, now: f64) {
        let in_grace = now - self.since < KEY_GRACE_S;
        let mut dropped_press = false;
        events.retain(|e| match e {
            egui::Event::Key {
                key,
                pressed: true,
                repeat,
                modifiers,
                ..
            } => {
                let fresh = self.held.insert(*key);
                if modifiers.ctrl && modifiers.shift {
                    return true;
                }
                if in_grace && fresh {
                    // Pressed during the grace period: it must be pressed again later.
                    self.stale.insert(*key);
                }
                let keep = !in_grace && !*repeat && !self.stale.contains(key);
                dropped_press = !keep;
                keep
            }
            egui::Event::Key {
                key,
                pressed: false,
                ..
            } => {
                self.held.remove(key);
                self.stale.remove(key);
                true
            }
            // The text a dropped key press types follows it in the same frame.
            egui::Event::Text(_) => !std::mem::take(&mut dropped_press),
            egui::Event::WindowFocused(false) => {
                // Releases while unfocused never arrive: nothing is known to be held.
                self.held.clear();
                true
            }
            _ => true,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use egui::{Event, Key, Modifiers};

    fn key(k: Key, pressed: bool, repeat: bool) -> Event {
        Event::Key {
            key: k,
            physical_key: None,
            pressed,
            repeat,
            modifiers: Modifiers::NONE,
        }
    }

    fn pass(g: &mut KeyGate, now: f64, mut ev: Vec<Event>) -> Vec<Event> {
        g.filter(&mut ev, now);
        ev
    }

    #[test]
    fn a_key_held_into_a_new_screen_counts_only_after_release_and_press() {
        let mut g = KeyGate::default();
        assert_eq!(
            pass(&mut g, 1.0, vec![key(Key::ArrowRight, true, false)]).len(),
            1
        );
        g.new_screen(2.0);
        // Held on: its repeats, after the grace period too, are dropped.
        assert!(pass(&mut g, 3.0, vec![key(Key::ArrowRight, true, true)]).is_empty());
        // A fresh press of another key counts once the grace period is over.
        assert_eq!(
            pass(&mut g, 3.0, vec![key(Key::Num4, true, false)]).len(),
            1
        );
        // Released, then pressed again: now it counts.
        assert_eq!(
            pass(&mut g, 3.1, vec![key(Key::ArrowRight, false, false)]).len(),
            1
        );
        assert_eq!(
            pass(&mut g, 3.2, vec![key(Key::ArrowRight, true, false)]).len(),
            1
        );
    }

    #[test]
    fn nothing_counts_in_the_grace_period_and_a_key_pressed_then_must_be_pressed_again() {
        let mut g = KeyGate::default();
        g.new_screen(10.0);
        let typed = vec![key(Key::Num3, true, false), Event::Text("3".into())];
        assert!(
            pass(&mut g, 10.1, typed).is_empty(),
            "the press and its text"
        );
        // Still held after the grace period: not fresh, not counted.
        assert!(pass(&mut g, 10.6, vec![key(Key::Num3, true, true)]).is_empty());
        pass(&mut g, 10.7, vec![key(Key::Num3, false, false)]);
        let again = vec![key(Key::Num3, true, false), Event::Text("3".into())];
        assert_eq!(pass(&mut g, 10.8, again).len(), 2);
    }

    #[test]
    fn operator_chords_pass_at_once() {
        let mut g = KeyGate::default();
        g.new_screen(0.0);
        let chord = Event::Key {
            key: Key::P,
            physical_key: None,
            pressed: true,
            repeat: false,
            modifiers: Modifiers::CTRL | Modifiers::SHIFT,
        };
        assert_eq!(pass(&mut g, 0.01, vec![chord]).len(), 1);
    }
}
