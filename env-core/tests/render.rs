//! The software renderer: projection, occlusion, clipping, determinism, silhouettes, allocation, and a
//! sample PNG written under the test target folder (`CARGO_TARGET_TMPDIR`), decoded back and checked.

use env_core::render::{
    demo_scene, encode_png, write_png, Camera, RenderOptions, Renderer, Scene, Shape,
};
use nalgebra::{Isometry3, Point3, Vector3};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// Counts allocations made by the current thread, to check that steady-state frames allocate nothing.
struct CountingAlloc;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|a| a.set(a.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|a| a.set(a.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

fn allocations() -> usize {
    ALLOCATIONS.with(|a| a.get())
}

const RED: [u8; 3] = [210, 40, 40];
const BLUE: [u8; 3] = [40, 60, 210];

/// Camera at (4, 0, 1) looking along −x at (0, 0, 1).
fn front_camera(width: u32, height: u32, fovy: f64) -> Camera {
    Camera::look_at(
        Point3::new(4.0, 0.0, 1.0),
        Point3::new(0.0, 0.0, 1.0),
        Vector3::z(),
        fovy,
        width,
        height,
    )
}

fn pixel(rgb: &[u8], width: u32, x: u32, y: u32) -> [u8; 3] {
    let i = ((y * width + x) * 3) as usize;
    [rgb[i], rgb[i + 1], rgb[i + 2]]
}

#[test]
fn sphere_appears_at_its_projected_pixel_and_corners_show_floor_and_sky() {
    let (w, h) = (160, 120);
    let camera = front_camera(w, h, 50.0);
    // The camera looks along −x, so world −y is image left.
    let centre = Point3::new(0.0, -0.6, 1.3);
    let mut scene = Scene::new();
    scene.sphere(centre, 0.2, RED);
    let mut renderer = Renderer::new(w, h);
    let rgb = renderer.render(&camera, &scene).to_vec();

    let q = camera.project(&centre).unwrap();
    assert!(
        q.x < 70.0 && q.y < 55.0,
        "the sphere is off-centre, up and to the left: {q:?}"
    );
    let (x, y) = (q.x as u32, q.y as u32);
    assert_eq!(renderer.item_at(x, y), Some(0));
    let c = pixel(&rgb, w, x, y);
    assert!(
        c[0] > c[1] + 40 && c[0] > c[2] + 40,
        "red at the projected centre, got {c:?}"
    );
    for (cx, cy) in [(0, 0), (w - 1, 0), (0, h - 1), (w - 1, h - 1)] {
        assert_eq!(
            renderer.item_at(cx, cy),
            None,
            "corner ({cx}, {cy}) is background"
        );
    }
    // Top corners: sky (blue above the horizon); bottom corners: grey floor in front of the camera.
    let sky = pixel(&rgb, w, 0, 0);
    assert!(sky[2] > sky[0], "sky is bluish, got {sky:?}");
    assert_eq!(renderer.depth_at(0, 0), None);
    let floor = pixel(&rgb, w, w - 1, h - 1);
    assert!(
        floor[0].abs_diff(floor[1]) < 12 && floor[1].abs_diff(floor[2]) < 12,
        "floor is grey, got {floor:?}"
    );
    let depth = renderer
        .depth_at(w - 1, h - 1)
        .expect("the floor has a depth");
    assert!(depth > 1.0 && depth < 4.0, "floor depth {depth}");
}

#[test]
fn a_nearer_box_occludes_a_farther_sphere_whatever_the_order() {
    let (w, h) = (96, 96);
    let camera = front_camera(w, h, 40.0);
    let near_box = Shape::Box {
        pose: Isometry3::translation(1.5, 0.0, 1.0),
        half_extents: Vector3::new(0.1, 0.2, 0.2),
    };
    let far_sphere = Shape::Sphere {
        center: Point3::new(-1.0, 0.0, 1.0),
        radius: 0.6,
    };
    let mut renderer = Renderer::new(w, h);
    for box_first in [true, false] {
        let mut scene = Scene::new();
        if box_first {
            scene.add(near_box, RED);
            scene.add(far_sphere, BLUE);
        } else {
            scene.add(far_sphere, BLUE);
            scene.add(near_box, RED);
        }
        let box_id = if box_first { 0 } else { 1 };
        let rgb = renderer.render(&camera, &scene).to_vec();
        assert_eq!(
            renderer.item_at(w / 2, h / 2),
            Some(box_id),
            "the box is in front at the centre"
        );
        let c = pixel(&rgb, w, w / 2, h / 2);
        assert!(c[0] > c[2] + 40, "centre is red, got {c:?}");
        // The sphere is larger on screen (radius 0.6 f / 5 ≈ 16 px vs the box's 0.2 f / 2.4 ≈ 11 px).
        assert_eq!(
            renderer.item_at(w / 2 + 13, h / 2),
            Some(1 - box_id),
            "the sphere shows beside the box"
        );
        let d_box = renderer.depth_at(w / 2, h / 2).unwrap();
        assert!(
            (d_box - 2.4).abs() < 0.01,
            "box front face at depth 4 − 1.6 = 2.4, got {d_box}"
        );
    }
}

#[test]
fn primitives_behind_the_camera_draw_nothing_and_straddling_ones_are_clipped() {
    let (w, h) = (64, 48);
    let camera = front_camera(w, h, 60.0);
    let mut renderer = Renderer::new(w, h);
    let empty = renderer.render(&camera, &Scene::new()).to_vec();

    let mut scene = Scene::new();
    scene.sphere(Point3::new(6.0, 0.0, 1.0), 0.5, RED);
    scene.capsule(
        Point3::new(5.0, -1.0, 1.0),
        Point3::new(5.0, 1.0, 1.0),
        0.3,
        RED,
    );
    scene.cuboid(
        Isometry3::translation(4.5, 0.0, 1.0),
        Vector3::new(0.2, 0.2, 0.2),
        RED,
    );
    scene.cylinder(
        Point3::new(8.0, 0.0, 0.5),
        Point3::new(8.0, 0.0, 1.5),
        0.4,
        RED,
    );
    let rgb = renderer.render(&camera, &scene).to_vec();
    assert_eq!(rgb, empty, "everything is behind the camera");

    // A capsule through the camera plane, and a box around the eye: clipped at the near plane.
    scene.clear();
    scene.capsule(
        Point3::new(6.0, 0.3, 0.9),
        Point3::new(1.0, 0.3, 0.9),
        0.1,
        RED,
    );
    scene.cuboid(
        Isometry3::translation(4.0, 0.0, 1.0),
        Vector3::new(0.3, 0.3, 0.3),
        BLUE,
    );
    let rgb = renderer.render(&camera, &scene).to_vec();
    assert_eq!(rgb.len(), (w * h * 3) as usize);
    let covered = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .filter(|&(x, y)| renderer.item_at(x, y) == Some(0))
        .count();
    assert!(
        covered > 0,
        "the part of the capsule in front of the camera is drawn"
    );
    // The camera is inside the box: its faces point away from the camera and are culled.
    assert!((0..h).all(|y| (0..w).all(|x| renderer.item_at(x, y) != Some(1))));
}

#[test]
fn invalid_and_buried_items_are_skipped() {
    let (w, h) = (64, 48);
    let camera = front_camera(w, h, 60.0);
    let mut renderer = Renderer::new(w, h);
    let empty = renderer.render(&camera, &Scene::new()).to_vec();
    let mut scene = Scene::new();
    scene.sphere(Point3::new(0.0, 0.0, 1.0), f64::NAN, RED);
    scene.sphere(Point3::new(0.0, f64::INFINITY, 1.0), 0.3, RED);
    scene.capsule(
        Point3::new(0.0, 0.0, 1.0),
        Point3::new(0.0, 0.0, 1.0),
        -1.0,
        RED,
    );
    scene.cuboid(
        Isometry3::translation(0.0, 0.0, 1.0),
        Vector3::new(0.1, 0.0, 0.1),
        RED,
    );
    // Entirely below the floor: hidden by it (and it casts no visible shadow).
    scene.sphere(Point3::new(0.0, 0.0, -1.0), 0.5, RED);
    let rgb = renderer.render(&camera, &scene).to_vec();
    assert_eq!(rgb, empty);
}

#[test]
fn identical_input_gives_identical_bytes_serial_or_parallel() {
    let camera = Camera::default_third_person(200, 150);
    let mut scene = Scene::new();
    demo_scene(&mut scene);
    let mut a = Renderer::new(200, 150);
    let first = a.render(&camera, &scene).to_vec();
    let second = a.render(&camera, &scene).to_vec();
    let mut b = Renderer::with_options(
        200,
        150,
        RenderOptions {
            parallel: true,
            ..RenderOptions::default()
        },
    );
    let parallel = b.render(&camera, &scene).to_vec();
    assert_eq!(first, second);
    assert_eq!(first, parallel);
}

#[test]
fn output_is_width_times_height_times_three_and_follows_the_camera() {
    let mut renderer = Renderer::new(32, 32);
    let mut scene = Scene::new();
    demo_scene(&mut scene);
    for (w, h) in [(32, 32), (50, 20), (7, 90), (1, 1), (0, 10)] {
        let camera = Camera::default_third_person(w, h);
        let n = renderer.render(&camera, &scene).len();
        assert_eq!(n, (w * h * 3) as usize, "{w}×{h}");
        assert_eq!((renderer.width(), renderer.height()), (w, h));
    }
}

#[test]
fn capsule_silhouette_width_matches_the_pinhole_model() {
    let (w, h) = (400, 400);
    let camera = front_camera(w, h, 40.0);
    let f = camera.focal_length_px();
    let mut renderer = Renderer::new(w, h);
    for (r, x) in [(0.05, 1.0), (0.1, 0.0), (0.25, -2.0)] {
        // Horizontal capsule across the view at depth d, axis along y.
        let d = 4.0 - x;
        let mut scene = Scene::new();
        scene.capsule(Point3::new(x, -0.5, 1.0), Point3::new(x, 0.5, 1.0), r, RED);
        renderer.render(&camera, &scene);
        let column = w / 2;
        let rows: Vec<u32> = (0..h)
            .filter(|&y| renderer.item_at(column, y) == Some(0))
            .collect();
        let measured = rows.len() as f64;
        // Exact silhouette of a cylinder seen side-on: 2 f r / sqrt(d² − r²) ≈ 2 r f / d.
        let expected = 2.0 * r * f / (d * d - r * r).sqrt();
        assert!(
            (measured - expected).abs() <= 1.5,
            "r = {r}, d = {d}: {measured} px, expected {expected:.2}"
        );
        assert_eq!(
            rows.last().unwrap() - rows[0] + 1,
            rows.len() as u32,
            "contiguous silhouette"
        );
        // The capsule's length: 1 m + 2 r, on the centre row.
        let cols = (0..w)
            .filter(|&x| renderer.item_at(x, h / 2) == Some(0))
            .count() as f64;
        let expected_len = (1.0 + 2.0 * r) * f / d;
        assert!(
            (cols - expected_len).abs() <= 2.0,
            "length {cols} px, expected {expected_len:.2}"
        );
    }
}

#[test]
fn the_default_camera_frames_the_whole_work_volume() {
    for (w, h) in [(480, 480), (640, 360), (360, 640)] {
        let camera = Camera::default_third_person(w, h);
        for i in 0..8 {
            let corner = Point3::new(
                if i & 1 == 0 { -2.2 } else { 1.3 },
                if i & 2 == 0 { -1.0 } else { 1.0 },
                if i & 4 == 0 { 0.0 } else { 2.0 },
            );
            let q = camera.project(&corner).expect("in front");
            assert!(
                q.x >= 0.0 && q.x <= w as f64 && q.y >= 0.0 && q.y <= h as f64,
                "{w}×{h}: {corner} → {q}"
            );
        }
    }
    let orbit = Camera::orbit(Point3::new(0.0, 0.0, 1.0), 3.0, -45.0, 30.0, 50.0, 64, 64);
    let q = orbit.project(&Point3::new(0.0, 0.0, 1.0)).unwrap();
    assert!((q.x - 32.0).abs() < 1e-9 && (q.y - 32.0).abs() < 1e-9);
    assert!(orbit.eye.x > 0.0 && orbit.eye.y < 0.0 && orbit.eye.z > 1.0);
}

#[test]
fn items_cast_soft_shadows_on_the_floor() {
    let (w, h) = (120, 120);
    let camera = Camera::look_at(
        Point3::new(0.0, -0.01, 6.0),
        Point3::origin(),
        Vector3::z(),
        50.0,
        w,
        h,
    );
    let mut scene = Scene::new();
    let options = RenderOptions {
        light_dir: Vector3::z(),
        ..RenderOptions::default()
    };
    // A ball 1 m up, lit from straight above: its shadow is centred under it, where the ball hides it, so
    // look at a ring just outside the ball's silhouette (penumbra) and farther out (lit).
    scene.sphere(Point3::new(0.0, 0.0, 1.0), 0.4, RED);
    let mut lit = Renderer::with_options(
        w,
        h,
        RenderOptions {
            shadows: false,
            ..options
        },
    );
    let mut shadowed = Renderer::with_options(w, h, options);
    let a = lit.render(&camera, &scene).to_vec();
    let b = shadowed.render(&camera, &scene).to_vec();
    let f = camera.focal_length_px();
    // Shadow radius on the floor (depth 6) vs the ball's silhouette (depth 5).
    let (shadow_px, ball_px) = (0.4 * f / 6.0, 0.4 * f / 5.0);
    assert!(
        shadow_px < ball_px,
        "a vertical light hides the shadow behind the ball"
    );
    let far = (60 + (ball_px * 2.0) as u32, 60);
    assert_eq!(
        pixel(&a, w, far.0, far.1),
        pixel(&b, w, far.0, far.1),
        "far from the ball the floor is lit"
    );
    // Tilt the light: the shadow moves out from under the ball.
    let tilted = RenderOptions {
        light_dir: Vector3::new(1.0, 0.0, 1.0),
        ..options
    };
    shadowed.set_options(tilted);
    lit.set_options(RenderOptions {
        shadows: false,
        ..tilted
    });
    let a = lit.render(&camera, &scene).to_vec();
    let b = shadowed.render(&camera, &scene).to_vec();
    // Shadow centre: (−1, 0, 0) on the floor.
    let q = camera.project(&Point3::new(-1.0, 0.0, 0.0)).unwrap();
    let (x, y) = (q.x as u32, q.y as u32);
    assert_eq!(shadowed.item_at(x, y), None);
    let (pa, pb) = (pixel(&a, w, x, y), pixel(&b, w, x, y));
    assert!(
        pb[0] + 30 < pa[0],
        "shadowed floor is darker: {pb:?} vs {pa:?}"
    );
}

#[test]
fn steady_state_frames_do_not_allocate() {
    let camera = Camera::default_third_person(160, 120);
    let mut scene = Scene::new();
    demo_scene(&mut scene);
    let mut renderer = Renderer::new(160, 120);
    renderer.render(&camera, &scene);
    let before = allocations();
    for _ in 0..3 {
        demo_scene(&mut scene);
        renderer.render(&camera, &scene);
    }
    assert_eq!(
        allocations() - before,
        0,
        "no allocation after the first frame"
    );
}

/// Reads an 8-bit RGB PNG as [`encode_png`] writes it (stored deflate blocks, filter 0 on every row),
/// checking the signature, every chunk's CRC-32, the header and the Adler-32: `(width, height, rgb)`.
fn decode_png(png: &[u8]) -> (u32, u32, Vec<u8>) {
    fn crc32(bytes: &[u8]) -> u32 {
        let mut c = 0xFFFF_FFFFu32;
        for &b in bytes {
            c ^= u32::from(b);
            for _ in 0..8 {
                c = if c & 1 != 0 {
                    0xEDB8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
            }
        }
        !c
    }
    let be32 = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    let (mut header, mut zlib, mut pos) = (Vec::new(), Vec::new(), 8);
    loop {
        let len = be32(&png[pos..]) as usize;
        let (kind, data) = (&png[pos + 4..pos + 8], &png[pos + 8..pos + 8 + len]);
        let crc = be32(&png[pos + 8 + len..]);
        assert_eq!(
            crc,
            crc32(&png[pos + 4..pos + 8 + len]),
            "CRC of chunk {kind:?}"
        );
        pos += 12 + len;
        match kind {
            b"IHDR" => header = data.to_vec(),
            b"IDAT" => zlib.extend_from_slice(data),
            b"IEND" => break,
            _ => {}
        }
    }
    assert_eq!(pos, png.len(), "nothing after IEND");
    let (width, height) = (be32(&header), be32(&header[4..]));
    assert_eq!(
        &header[8..],
        &[8, 2, 0, 0, 0],
        "8-bit RGB, deflate, no interlace"
    );
    assert_eq!(zlib[0] & 0x0F, 8, "zlib method: deflate");
    assert_eq!(
        (u16::from(zlib[0]) << 8 | u16::from(zlib[1])) % 31,
        0,
        "zlib check bits"
    );
    let (mut raw, mut at) = (Vec::new(), 2);
    loop {
        assert_eq!(zlib[at] & 0b110, 0, "stored deflate block");
        let n = u16::from_le_bytes([zlib[at + 1], zlib[at + 2]]);
        assert_eq!(!n, u16::from_le_bytes([zlib[at + 3], zlib[at + 4]]), "NLEN");
        raw.extend_from_slice(&zlib[at + 5..at + 5 + n as usize]);
        let last = zlib[at] & 1 == 1;
        at += 5 + n as usize;
        if last {
            break;
        }
    }
    let (mut a, mut b) = (1u32, 0u32);
    for &x in &raw {
        a = (a + u32::from(x)) % 65_521;
        b = (b + a) % 65_521;
    }
    assert_eq!(be32(&zlib[at..]), (b << 16) | a, "Adler-32");
    let row = width as usize * 3;
    assert_eq!(raw.len(), (row + 1) * height as usize);
    let mut rgb = Vec::with_capacity(row * height as usize);
    for line in raw.chunks_exact(row + 1) {
        assert_eq!(line[0], 0, "filter type None");
        rgb.extend_from_slice(&line[1..]);
    }
    (width, height, rgb)
}

/// Writes `render_sample.png` under the test target folder (the demo scene, third-person view, plus a
/// green ball, a purple box and a yellow capsule), so a person can look at it; reads the file back and
/// checks that it holds exactly the rendered pixels and that each added item shows its colour where it
/// projects.
#[test]
fn writes_a_sample_image_that_decodes_to_the_rendered_pixels() {
    let (w, h) = (480, 480);
    let camera = Camera::default_third_person(w, h);
    let mut scene = Scene::new();
    demo_scene(&mut scene);
    let ball = Point3::new(0.8, 0.7, 0.25);
    let box_centre = Vector3::new(-1.2, 0.8, 0.2);
    let (capsule_a, capsule_b) = (Point3::new(0.9, -0.9, 0.1), Point3::new(0.3, -0.9, 0.6));
    let first_added = scene.len();
    scene.sphere(ball, 0.25, [90, 170, 90]);
    scene.cuboid(
        Isometry3::new(box_centre, Vector3::new(0.0, 0.0, 0.5)),
        Vector3::new(0.2, 0.3, 0.2),
        [150, 90, 170],
    );
    scene.capsule(capsule_a, capsule_b, 0.1, [200, 190, 80]);
    let mut renderer = Renderer::new(w, h);
    let rgb = renderer.render(&camera, &scene).to_vec();
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("render_sample.png");
    write_png(&path, w, h, &rgb).unwrap();

    let file = std::fs::read(&path).unwrap();
    assert_eq!(file, encode_png(w, h, &rgb).unwrap());
    let (dw, dh, decoded) = decode_png(&file);
    assert_eq!((dw, dh), (w, h));
    assert!(decoded == rgb, "the file decodes to the rendered pixels");

    // Each added item is the one seen at its projected centre, in its own hue (shading only scales it).
    let capsule_mid = Point3::from((capsule_a.coords + capsule_b.coords) / 2.0);
    type HueTest = fn([u8; 3]) -> bool;
    let hues: [(Point3<f64>, &str, HueTest); 3] = [
        (ball, "green", |c| c[1] > c[0] + 30 && c[1] > c[2] + 30),
        (Point3::from(box_centre), "purple", |c| {
            c[0] > c[1] + 20 && c[2] > c[1] + 20
        }),
        (capsule_mid, "yellow", |c| {
            c[0] > c[2] + 40 && c[1] > c[2] + 40
        }),
    ];
    for (k, (centre, name, hue)) in hues.into_iter().enumerate() {
        let q = camera.project(&centre).expect("in front of the camera");
        let (x, y) = (q.x as u32, q.y as u32);
        assert_eq!(
            renderer.item_at(x, y),
            Some(first_added + k),
            "{name} item at ({x}, {y})"
        );
        let c = pixel(&decoded, w, x, y);
        assert!(hue(c), "{name} at ({x}, {y}), got {c:?}");
    }
    // The view's top corners are sky (bluish, nothing drawn).
    for x in [0, w - 1] {
        let c = pixel(&decoded, w, x, 0);
        assert!(
            c[2] > c[0] && renderer.item_at(x, 0).is_none(),
            "sky at ({x}, 0), got {c:?}"
        );
    }
}

/// Debug views of the sample scene (top, side, back): `render_view_*.png` under the test target folder.
#[test]
#[ignore]
fn writes_debug_views() {
    let (w, h) = (480, 480);
    let mut scene = Scene::new();
    demo_scene(&mut scene);
    let mut renderer = Renderer::new(w, h);
    for (name, camera) in [
        (
            "top",
            Camera::look_at(
                Point3::new(0.0, -0.01, 6.0),
                Point3::origin(),
                Vector3::z(),
                60.0,
                w,
                h,
            ),
        ),
        (
            "side",
            Camera::orbit(Point3::new(0.0, 0.0, 1.0), 4.0, 90.0, 10.0, 50.0, w, h),
        ),
        (
            "back",
            Camera::orbit(Point3::new(-0.3, 0.0, 1.0), 3.5, 150.0, 25.0, 55.0, w, h),
        ),
    ] {
        let rgb = renderer.render(&camera, &scene);
        let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
            .join(format!("render_view_{name}.png"));
        write_png(path, w, h, rgb).unwrap();
    }
}
