//! The program's run-time assets, from `assets/`, embedded at build time so that the binary
//! runs from any folder: the fonts the window and the plots use, and the window icon.

/// Ubuntu Light (Ubuntu Font Licence, assets/fonts/UFL.txt): the UI's and the plots' text.
pub const UBUNTU_LIGHT: &[u8] = include_bytes!("../assets/fonts/Ubuntu-Light.ttf");
/// Hack (MIT and Bitstream Vera licences, assets/fonts/Hack-Regular.txt): monospaced text.
pub const HACK_REGULAR: &[u8] = include_bytes!("../assets/fonts/Hack-Regular.ttf");
/// The window icon: a blue car beside an orange dot (64x64 PNG).
pub const ICON_PNG: &[u8] = include_bytes!("../assets/icon.png");

/// The icon as 8-bit RGBA, with its size.
pub fn icon_rgba() -> anyhow::Result<(Vec<u8>, u32, u32)> {
    let img = image::load_from_memory_with_format(ICON_PNG, image::ImageFormat::Png)?.to_rgba8();
    let (w, h) = img.dimensions();
    Ok((img.into_raw(), w, h))
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_embedded_assets_load() {
        let (rgba, w, h) = super::icon_rgba().unwrap();
        assert_eq!((w, h), (64, 64));
        assert_eq!(rgba.len(), 64 * 64 * 4);
        // TrueType outlines: the sfnt version 1.0 tag.
        for font in [super::UBUNTU_LIGHT, super::HACK_REGULAR] {
            assert_eq!(&font[..4], &[0, 1, 0, 0]);
        }
    }
}
