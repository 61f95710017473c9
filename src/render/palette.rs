//! Colours (sRGB, 0..1). The human's car is blue and the autonomous car orange in every condition,
//! so colour never gives the condition away.

pub type Rgba = [f32; 4];

const fn rgb(r: u8, g: u8, b: u8) -> Rgba {
    [r as f32 / 255.0, g as f32 / 255.0, b as f32 / 255.0, 1.0]
}

pub const GRASS: Rgba = rgb(86, 128, 62);
pub const ASPHALT: Rgba = rgb(64, 66, 70);
pub const SHOULDER_LINE: Rgba = rgb(236, 236, 230);
pub const PAINT: Rgba = rgb(240, 240, 235);
pub const BUILDING: Rgba = rgb(150, 126, 108);
pub const BUILDING_EDGE: Rgba = rgb(96, 78, 66);
pub const ROOF_RIDGE: Rgba = rgb(128, 106, 90);
pub const ISLAND: Rgba = rgb(70, 118, 52);
pub const KERB: Rgba = rgb(196, 196, 190);
pub const HUMAN_CAR: Rgba = rgb(40, 110, 235);
pub const ROBOT_CAR: Rgba = rgb(245, 140, 20);
pub const GLASS: Rgba = rgb(28, 36, 48);
pub const HEADLIGHT: Rgba = rgb(255, 244, 190);
/// Brake lights off and on (the shader picks one per the instance's light bits).
pub const BRAKE_OFF: Rgba = rgb(110, 20, 20);
pub const BRAKE_ON: Rgba = rgb(255, 30, 30);
/// Indicators on (off, they take the body's dark shade).
pub const INDICATOR_ON: Rgba = rgb(255, 190, 0);
pub const CAR_SHADOW: Rgba = [0.0, 0.0, 0.0, 0.35];
