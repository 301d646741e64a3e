//! Frames of an environment from env-core's software renderer (`env_core::render`, scene from
//! `env_core::env::draw::draw_scene`), and the camera argument of `render(...)`.

use env_core::env::draw::draw_scene;
use env_core::env::Env;
use env_core::render::{Camera, Renderer, Scene};
use env_core::Error;
use nalgebra::Point3;
use numpy::{PyArray1, PyArray3, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors;

/// Keys accepted in a camera dict.
const CAMERA_KEYS: &str = "distance, azimuth, elevation, fovy, target";

/// A camera request: the default third-person view or an orbit around a target.
#[derive(Debug, Clone, Copy)]
pub enum CameraSpec {
    /// `Camera::default_third_person(width, height)`.
    Default {
        /// Image width (px).
        width: u32,
        /// Image height (px).
        height: u32,
    },
    /// `Camera::orbit(...)`; missing keys take the default view's values.
    Orbit {
        /// Look-at point (world, m).
        target: [f64; 3],
        /// Eye distance from the target (m).
        distance: f64,
        /// Azimuth in the floor plane from +x toward +y (deg).
        azimuth: f64,
        /// Elevation above the floor plane (deg).
        elevation: f64,
        /// Vertical field of view (deg).
        fovy: f64,
        /// Image width (px).
        width: u32,
        /// Image height (px).
        height: u32,
    },
}

impl CameraSpec {
    /// Parses `None` or a dict of camera keys; unknown keys or non-finite values raise
    /// `InvalidOptionError` (a `ValueError`).
    pub fn from_py(
        py: Python<'_>,
        camera: Option<&Bound<'_, PyDict>>,
        width: u32,
        height: u32,
    ) -> PyResult<Self> {
        if width == 0 || height == 0 || width > 8192 || height > 8192 {
            return Err(errors::to_py(
                py,
                Error::InvalidOption {
                    name: "width/height".into(),
                    value: format!("{width}x{height}"),
                    allowed: "1..=8192 pixels each".into(),
                },
            ));
        }
        let Some(camera) = camera else {
            return Ok(Self::Default { width, height });
        };
        // The default third-person view, as an orbit: eye (2.6, -2.6, 2.0), target (-0.2, 0, 0.9).
        let (mut target, mut distance, mut azimuth, mut elevation, mut fovy): (
            [f64; 3],
            f64,
            f64,
            f64,
            f64,
        ) = ([-0.2, 0.0, 0.9], 3.976, -42.88, 16.06, 50.0);
        let bad = |key: &str, value: String| {
            errors::to_py(
                py,
                Error::InvalidOption {
                    name: format!("camera[{key:?}]"),
                    value,
                    allowed: CAMERA_KEYS.into(),
                },
            )
        };
        for (key, value) in camera.iter() {
            let key: String = key.extract().map_err(|_| bad("?", key.to_string()))?;
            let scalar = |name: &str| -> PyResult<f64> {
                value.extract().map_err(|_| bad(name, value.to_string()))
            };
            match key.as_str() {
                "target" => {
                    target = value
                        .extract()
                        .map_err(|_| bad("target", "(not 3 floats)".into()))?
                }
                "distance" => distance = scalar("distance")?,
                "azimuth" => azimuth = scalar("azimuth")?,
                "elevation" => elevation = scalar("elevation")?,
                "fovy" => fovy = scalar("fovy")?,
                other => return Err(bad(other, "(unknown key)".into())),
            }
        }
        if !(target.iter().all(|v| v.is_finite()) && distance.is_finite() && distance > 0.0) {
            return Err(bad("distance/target", format!("{distance}, {target:?}")));
        }
        if !(azimuth.is_finite()
            && elevation.is_finite()
            && fovy.is_finite()
            && fovy > 1.0
            && fovy < 179.0)
        {
            return Err(bad(
                "azimuth/elevation/fovy",
                format!("{azimuth}, {elevation}, {fovy}"),
            ));
        }
        Ok(Self::Orbit {
            target,
            distance,
            azimuth,
            elevation,
            fovy,
            width,
            height,
        })
    }

    fn camera(&self) -> Camera {
        match *self {
            Self::Default { width, height } => Camera::default_third_person(width, height),
            Self::Orbit {
                target,
                distance,
                azimuth,
                elevation,
                fovy,
                width,
                height,
            } => Camera::orbit(
                Point3::from(target),
                distance,
                azimuth,
                elevation,
                fovy,
                width,
                height,
            ),
        }
    }
}

/// The renderer and scene buffers of one environment, kept between frames.
#[derive(Default)]
pub struct Frames {
    renderer: Option<Renderer>,
    scene: Scene,
}

impl Frames {
    /// Renders `env` as it is now (`InvalidCall` before the first reset); returns the RGB bytes.
    pub fn render(&mut self, env: &Env, spec: &CameraSpec) -> env_core::Result<Vec<u8>> {
        let state = env
            .state()
            .ok_or_else(|| Error::InvalidCall("render() called before reset()".into()))?;
        let camera = spec.camera();
        draw_scene(env.world(), state, env.config(), &mut self.scene);
        let renderer = self
            .renderer
            .get_or_insert_with(|| Renderer::new(camera.width, camera.height));
        Ok(renderer.render(&camera, &self.scene).to_vec())
    }
}

/// `(height, width, 3)` uint8 array from RGB bytes.
pub fn frame_array<'py>(
    py: Python<'py>,
    rgb: Vec<u8>,
    width: u32,
    height: u32,
) -> PyResult<Bound<'py, PyArray3<u8>>> {
    PyArray1::from_vec(py, rgb).reshape([height as usize, width as usize, 3])
}
