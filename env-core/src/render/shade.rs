//! Deferred shading: one pass over the G-buffer turns normals, item colours, floor and sky into sRGB bytes.
//!
//! The background (floor and sky) depends only on the camera and the light, so it is computed once per
//! camera ([`BackgroundCache`]): the sky and fully lit floor as bytes, and per floor pixel what it takes to
//! shade it again under a shadow (floor point, checkerboard mix, fog); a frame then
//! shades the items' pixels, blends the floor pixels under shadows, and copies the rest.
//!
//! Surfaces get a hemisphere ambient (sky above, ground bounce below), a warm key light (Lambert plus a
//! Blinn–Phong highlight) and a weak cool fill from the opposite side, in linear RGB; the floor gets the same
//! ambient and key light, the key attenuated by the soft shadows. Everything fades into the horizon colour
//! with distance, and is encoded to sRGB through a lookup table.

use super::camera::CameraFrame;
use super::floor::{fog, Background};
use super::raster::{Targets, NO_ITEM};
use super::shadow::ShadowMap;
use nalgebra::Vector3;

/// Entries of the linear → sRGB table.
const LUT_SIZE: usize = 4096;

/// Light rig, linear RGB.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Lighting {
    /// Unit direction toward the key light.
    pub key_dir: [f32; 3],
    /// Key light colour and intensity.
    pub key: [f32; 3],
    /// Unit direction toward the fill light.
    pub fill_dir: [f32; 3],
    /// Fill light colour and intensity.
    pub fill: [f32; 3],
    /// Ambient from above (normals pointing up).
    pub sky_ambient: [f32; 3],
    /// Ambient from below (normals pointing down).
    pub ground_ambient: [f32; 3],
    /// Strength of the specular highlight.
    pub specular: f32,
}

impl Lighting {
    /// The rig for a key light toward `key_dir` (unit, world).
    pub fn new(key_dir: &Vector3<f64>) -> Self {
        let fill = Vector3::new(-key_dir.x, -key_dir.y, 0.35).normalize();
        let f32s = |v: &Vector3<f64>| [v.x as f32, v.y as f32, v.z as f32];
        Self {
            key_dir: f32s(key_dir),
            key: [1.0, 0.96, 0.9],
            fill_dir: f32s(&fill),
            fill: [0.12, 0.14, 0.18],
            sky_ambient: [0.30, 0.33, 0.38],
            ground_ambient: [0.14, 0.13, 0.12],
            specular: 0.22,
        }
    }

    /// Outgoing linear colour of a surface with unit normal `n`, unit direction to the viewer `v`, albedo
    /// `albedo`, key light visibility `key_visible` and whether it is glossy.
    #[inline]
    fn surface(
        &self,
        n: [f32; 3],
        v: [f32; 3],
        albedo: [f32; 3],
        key_visible: f32,
        glossy: bool,
    ) -> [f32; 3] {
        let dot = |a: [f32; 3], b: [f32; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        let n_key = dot(n, self.key_dir).max(0.0) * key_visible;
        let n_fill = dot(n, self.fill_dir).max(0.0);
        let hemi = 0.5 + 0.5 * n[2];
        let mut spec = 0.0;
        if glossy && n_key > 0.0 {
            let h = [
                self.key_dir[0] + v[0],
                self.key_dir[1] + v[1],
                self.key_dir[2] + v[2],
            ];
            let hn = dot(h, h).sqrt().max(1e-6);
            let mut s = (dot(n, h) / hn).max(0.0);
            // s^32 by squaring.
            for _ in 0..5 {
                s *= s;
            }
            spec = self.specular * s * n_key.sqrt();
        }
        std::array::from_fn(|k| {
            let ambient =
                self.ground_ambient[k] + hemi * (self.sky_ambient[k] - self.ground_ambient[k]);
            albedo[k] * (ambient + n_key * self.key[k] + n_fill * self.fill[k]) + spec * self.key[k]
        })
    }
}

/// The linear → sRGB encoding table.
pub(crate) fn srgb_lut() -> Vec<u8> {
    // 4096 entries: fine enough that dark gradients do not band.
    (0..LUT_SIZE)
        .map(|i| {
            let c = i as f64 / (LUT_SIZE - 1) as f64;
            let s = if c <= 0.003_130_8 {
                12.92 * c
            } else {
                1.055 * c.powf(1.0 / 2.4) - 0.055
            };
            (s * 255.0).round().clamp(0.0, 255.0) as u8
        })
        .collect()
}

/// Encodes a linear value through the sRGB table.
#[inline]
fn encode(lut: &[u8], c: f32) -> u8 {
    lut[(c.clamp(0.0, 1.0) * (LUT_SIZE - 1) as f32 + 0.5) as usize]
}

#[inline]
fn f32s(v: Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

/// A floor pixel of the background.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct FloorPixel {
    /// Floor point seen through the pixel, world x and y.
    hit: [f32; 2],
    /// Checkerboard mix between the two floor colours (box filtered), `[0, 1]`.
    mix: f32,
    /// Fog fraction.
    fog: f32,
}

/// Linear colour of a floor pixel whose key light visibility is `lit`.
#[inline]
fn floor_colour(fp: &FloorPixel, lit: f32, c: &FloorConstants, bg: &Background) -> [f32; 3] {
    std::array::from_fn(|k| {
        let albedo = bg.floor_a[k] + fp.mix * (bg.floor_b[k] - bg.floor_a[k]);
        let surface = albedo * (c.shadowed[k] + lit * c.key[k]);
        surface + fp.fog * (bg.horizon[k] - surface)
    })
}

/// The floor's lighting: its normal is ±z (facing the camera), so two constants, without and with the key.
pub(crate) struct FloorConstants {
    shadowed: [f32; 3],
    key: [f32; 3],
}

impl FloorConstants {
    /// The floor's lighting seen from a camera at height `eye_z`.
    pub fn new(lighting: &Lighting, eye_z: f64) -> Self {
        let up = if eye_z >= 0.0 { 1.0 } else { -1.0 };
        let shadowed = lighting.surface([0.0, 0.0, up], [0.0; 3], [1.0; 3], 0.0, false);
        let lit = lighting.surface([0.0, 0.0, up], [0.0; 3], [1.0; 3], 1.0, false);
        Self {
            shadowed,
            key: std::array::from_fn(|k| lit[k] - shadowed[k]),
        }
    }
}

/// One row of the background buffers: index, inverse depth, bytes, floor pixels.
type BackgroundRow<'a> = (usize, ((&'a mut [f32], &'a mut [u8]), &'a mut [FloorPixel]));

/// Floor and sky for one camera and light, kept between frames.
#[derive(Debug, Clone, Default)]
pub(crate) struct BackgroundCache {
    /// What the cache was built for: camera, floor flag, light direction.
    key: Option<(super::Camera, bool, [f64; 3])>,
    /// Inverse view depth of the floor per pixel (0 for sky): the G-buffer's initial depth.
    pub inv_depth: Vec<f32>,
    /// The background fully lit, sRGB bytes.
    rgb: Vec<u8>,
    /// Floor pixels' colours.
    floor: Vec<FloorPixel>,
}

impl BackgroundCache {
    /// Makes the cache match `camera` (rebuilding it only if the camera, floor flag or light changed).
    #[allow(clippy::too_many_arguments)]
    pub fn update(
        &mut self,
        camera: &super::Camera,
        frame: &CameraFrame,
        floor: bool,
        lighting: &Lighting,
        background: &Background,
        lut: &[u8],
        parallel: bool,
    ) {
        let key = Some((*camera, floor, lighting.key_dir.map(|v| v as f64)));
        let n = frame.width * frame.height;
        if self.key == key && self.inv_depth.len() == n {
            return;
        }
        self.key = key;
        self.inv_depth.resize(n, 0.0);
        self.rgb.resize(3 * n, 0);
        self.floor.resize(n, FloorPixel::default());
        let w = frame.width;
        let row = |(y, ((depth, rgb), floor_px)): BackgroundRow| {
            background_row(
                frame, floor, lighting, background, lut, y, depth, rgb, floor_px,
            )
        };
        if parallel {
            use rayon::prelude::*;
            self.inv_depth
                .par_chunks_exact_mut(w)
                .zip(self.rgb.par_chunks_exact_mut(3 * w))
                .zip(self.floor.par_chunks_exact_mut(w))
                .enumerate()
                .for_each(row);
        } else {
            self.inv_depth
                .chunks_exact_mut(w)
                .zip(self.rgb.chunks_exact_mut(3 * w))
                .zip(self.floor.chunks_exact_mut(w))
                .enumerate()
                .for_each(row);
        }
    }
}

/// Computes one row of the background: floor by ray–plane intersection (checkerboard box filtered over the
/// pixel's footprint, ambient and key light, fog), sky elsewhere.
#[allow(clippy::too_many_arguments)]
fn background_row(
    frame: &CameraFrame,
    floor: bool,
    lighting: &Lighting,
    bg: &Background,
    lut: &[u8],
    row: usize,
    inv_depth: &mut [f32],
    rgb: &mut [u8],
    floor_px: &mut [FloorPixel],
) {
    let eye = frame.eye;
    let ray_row = frame.ray(0.5, row as f64 + 0.5);
    let step = frame.right / frame.focal;
    let constants = FloorConstants::new(lighting, eye.z);
    let neg_inv_eye_z = -1.0 / eye.z;
    let (ax, ay) = (
        f32s(frame.right / frame.focal),
        f32s(-frame.up / frame.focal),
    );
    let pixels = inv_depth
        .iter_mut()
        .zip(rgb.chunks_exact_mut(3))
        .zip(floor_px.iter_mut());
    for (x, ((depth, out), fp)) in pixels.enumerate() {
        let ray64 = ray_row + step * x as f64;
        // Floor inverse depth −ray.z / eye.z (ray scaled to unit forward component), if in front.
        let iz = if floor && eye.z.abs() > 1e-9 {
            (ray64.z * neg_inv_eye_z).max(0.0)
        } else {
            0.0
        };
        *depth = iz as f32;
        let ray = f32s(ray64);
        let ray_len = (ray[0] * ray[0] + ray[1] * ray[1] + ray[2] * ray[2]).sqrt();
        let colour = if iz > 0.0 {
            let t64 = 1.0 / iz;
            let t = t64 as f32;
            fp.hit = [
                (eye.x + ray64.x * t64) as f32,
                (eye.y + ray64.y * t64) as f32,
            ];
            // d(hit)/d(pixel) = t · (a − ray · a.z / ray.z) for each screen axis a; t / ray.z = −t² / eye.z.
            let k = t * t * neg_inv_eye_z as f32;
            let (dxx, dxy) = (
                t * ax[0] - ray[0] * (ax[2] * k),
                t * ax[1] - ray[1] * (ax[2] * k),
            );
            let (dyx, dyy) = (
                t * ay[0] - ray[0] * (ay[2] * k),
                t * ay[1] - ray[1] * (ay[2] * k),
            );
            fp.mix = bg.checker(
                fp.hit[0],
                fp.hit[1],
                dxx.abs().max(dyx.abs()),
                dxy.abs().max(dyy.abs()),
            );
            fp.fog = fog(t * ray_len, bg.fog_distance);
            floor_colour(fp, 1.0, &constants, bg)
        } else {
            bg.sky(ray[2] / ray_len)
        };
        for k in 0..3 {
            out[k] = encode(lut, colour[k]);
        }
    }
}

/// Everything a frame's shading pass reads.
pub(crate) struct ShadeInputs<'a> {
    /// Camera of the frame.
    pub frame: &'a CameraFrame,
    /// G-buffer.
    pub targets: &'a Targets,
    /// Linear albedo per item.
    pub albedo: &'a [[f32; 3]],
    /// Floor shadows.
    pub shadows: &'a ShadowMap,
    /// Light rig.
    pub lighting: &'a Lighting,
    /// Background of this camera.
    pub background: &'a BackgroundCache,
    /// Floor and sky colours.
    pub colours: &'a Background,
    /// Linear → sRGB table.
    pub lut: &'a [u8],
}

/// Shades one image row (`rgb`: its `3 · width` bytes): items lit per pixel, floor pixels darkened by
/// shadows, the rest copied from the background.
pub(crate) fn shade_row(inp: &ShadeInputs, row: usize, rgb: &mut [u8]) {
    let frame = inp.frame;
    let width = inp.targets.width;
    let span = row * width..(row + 1) * width;
    let items = &inp.targets.item[span.clone()];
    let inv_depth = &inp.targets.inv_depth[span.clone()];
    let normals = &inp.targets.normal[span.clone()];
    let floor = &inp.background.floor[span.clone()];
    rgb.copy_from_slice(&inp.background.rgb[3 * span.start..3 * span.end]);

    let ray0 = f32s(frame.ray(0.5, row as f64 + 0.5));
    let step = f32s(frame.right / frame.focal);
    let (lighting, lut, fog_distance, horizon) = (
        inp.lighting,
        inp.lut,
        inp.colours.fog_distance,
        inp.colours.horizon,
    );
    let background_depth = &inp.background.inv_depth[span];
    let floor_constants = FloorConstants::new(lighting, frame.eye.z);
    let pixels = rgb
        .chunks_exact_mut(3)
        .zip(items)
        .zip(inv_depth)
        .zip(normals)
        .zip(floor)
        .zip(background_depth);
    for (x, (((((out, &id), &iz), raw), fp), &bg_iz)) in pixels.enumerate() {
        let colour: [f32; 3] = if id != NO_ITEM {
            let xf = x as f32;
            let ray = [
                ray0[0] + step[0] * xf,
                ray0[1] + step[1] * xf,
                ray0[2] + step[2] * xf,
            ];
            let ray_len = (ray[0] * ray[0] + ray[1] * ray[1] + ray[2] * ray[2]).sqrt();
            let len = (raw[0] * raw[0] + raw[1] * raw[1] + raw[2] * raw[2])
                .sqrt()
                .max(1e-20);
            let n = [raw[0] / len, raw[1] / len, raw[2] / len];
            let inv_len = -1.0 / ray_len;
            let v = [ray[0] * inv_len, ray[1] * inv_len, ray[2] * inv_len];
            let c = lighting.surface(n, v, inp.albedo[id as usize], 1.0, true);
            let f = fog(ray_len / iz, fog_distance);
            std::array::from_fn(|k| c[k] + f * (horizon[k] - c[k]))
        } else if bg_iz > 0.0 {
            let lit = inp.shadows.sample(fp.hit[0], fp.hit[1]);
            if lit >= 1.0 {
                continue;
            }
            floor_colour(fp, lit, &floor_constants, inp.colours)
        } else {
            continue;
        };
        for k in 0..3 {
            out[k] = encode(lut, colour[k]);
        }
    }
}
