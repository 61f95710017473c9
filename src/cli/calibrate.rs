//! `influence-sim calibrate`: the wheel and pedal calibration wizard.

use clap::Args;

#[derive(Args, Debug, Clone)]
pub struct CalibrateArgs {}

pub fn run(_args: &CalibrateArgs) -> anyhow::Result<()> {
    Err(super::NotImplemented("calibrate").into())
}
