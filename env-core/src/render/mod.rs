//! Headless software renderer: no GPU, no window, deterministic bytes.
//!
//! A frame is a [`Scene`] (spheres, capsules, flat-capped cylinders and boxes with colours, refilled by the
//! caller each frame) seen by a [`Camera`]. [`Renderer::render`] tessellates the primitives from cached unit
//! meshes, rasterises them with a z-buffer (near-plane clipping, back-face culling, perspective-correct depth
//! and normals), then shades each pixel once: hemisphere ambient, Lambert key and fill lights and a Blinn–Phong
//! highlight in linear RGB, a box-filtered checkerboard floor at `z = 0` with soft drop shadows, a sky gradient
//! and distance fog, encoded to sRGB. The image is `height × width × 3` bytes, top row first.
//!
//! World frame: x forward, y left, z up, metres; the floor is `z = 0`.
//!
//! Files, one concept each: `camera` (pose and projection), `scene` (what to draw), `mesh` (unit
//! meshes and levels of detail), `raster` (clipping and scan conversion into the G-buffer), `shadow` (floor
//! shadows), `floor` (checkerboard and sky), `shade` (lighting), `renderer` (the frame recipe), `png` (image
//! files), `demo` (a fixture scene).
//!
//! # Example
//! ```
//! use env_core::render::{demo_scene, encode_png, Camera, Renderer, Scene};
//!
//! let camera = Camera::default_third_person(160, 120);
//! let mut scene = Scene::new();
//! demo_scene(&mut scene);
//! let mut renderer = Renderer::new(160, 120);
//! let png = encode_png(160, 120, renderer.render(&camera, &scene)).unwrap();
//! assert!(png.len() > 160 * 120 * 3);
//! ```

mod camera;
mod demo;
mod floor;
mod mesh;
mod png;
mod raster;
mod renderer;
mod scene;
mod shade;
mod shadow;

pub use camera::Camera;
pub use demo::demo_scene;
pub use png::{encode_png, write_png, write_ppm};
pub use renderer::{RenderOptions, Renderer};
pub use scene::{DrawItem, Rgb, Scene, Shape};
