//! wgpu drawing of the scenes, and offscreen capture.
