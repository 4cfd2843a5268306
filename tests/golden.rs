//! Golden images: small renders of two SPD scenes (`balls-4`, `teapot-6`)
//! and of the built-in default scene, compared with the PNGs stored in
//! `tests/golden/`.
//!
//! Each is rendered at 64x64 with brute force, one sample per pixel at the
//! pixel centre, ray depth 5 (the defaults of `octobeam render`).
//!
//! **Tolerance.** A render matches when at most 0.5 % of its pixels (20 of
//! 4096) have a channel more than 2/255 away from the stored image. On one
//! machine the render is deterministic to the bit; the tolerance absorbs what
//! another CPU or libm may change (the last bits of `tan`, `powf`, `sqrt`
//! flipping a quantised value, or a grazing ray flipping a pixel), while a
//! real change to the camera, the intersection routines or the shading moves
//! far more pixels than that.
//!
//! **Regenerating.** After an intended change to the images, run
//!
//! ```text
//! OCTOBEAM_BLESS=1 cargo test --release --test golden
//! ```
//!
//! which overwrites `tests/golden/*.png` with the current renders; look at
//! them before committing. When a comparison fails, the test writes the
//! render to `target/tmp/golden/` for inspection.

use octobeam::accel::AccelSpec;
use octobeam::render::{self, RenderSettings};
use octobeam::scene::Scene;
use octobeam::visibility::RayByRay;
use std::path::{Path, PathBuf};

mod common;

const SIDE: u32 = 64;
/// Largest channel difference, in 1/255 steps, that is not counted.
const CHANNEL_TOLERANCE: u8 = 2;
/// Largest share of pixels allowed beyond [`CHANNEL_TOLERANCE`].
const PIXEL_SHARE: f64 = 0.005;

fn golden_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("tests/golden/{name}-{SIDE}.png"))
}

/// Renders `scene` at `SIDE x SIDE` with brute force; 8-bit RGB.
fn render_rgb8(scene: &Scene) -> Vec<u8> {
    let brute = AccelSpec::Brute.build(&scene.objects);
    let mut settings = RenderSettings::for_scene(scene);
    (settings.width, settings.height) = (SIDE, SIDE);
    let out = render::render(
        scene,
        &*brute,
        &RayByRay { accel: &*brute },
        &settings,
        &|| {},
    )
    .expect("the scene's camera is valid");
    out.image.to_rgb8()
}

/// Decodes an 8-bit RGB PNG into its width, height and bytes.
fn read_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| {
        panic!(
            "{}: {e}; create it with OCTOBEAM_BLESS=1 cargo test --release --test golden",
            path.display()
        )
    });
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut bytes = vec![0; reader.output_buffer_size()];
    let info = reader
        .next_frame(&mut bytes)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(
        (info.color_type, info.bit_depth),
        (png::ColorType::Rgb, png::BitDepth::Eight),
        "{}: expected 8-bit RGB",
        path.display()
    );
    bytes.truncate(info.buffer_size());
    (info.width, info.height, bytes)
}

fn write_png(path: &Path, rgb: &[u8]) {
    let mut image = octobeam::render::image::Image::new(SIDE, SIDE);
    for (pixel, c) in image.pixels.iter_mut().zip(rgb.chunks_exact(3)) {
        *pixel = octobeam::math::Vec3::new(c[0] as f64, c[1] as f64, c[2] as f64) / 255.0;
    }
    // Quantising v / 255 again gives back v exactly.
    assert_eq!(image.to_rgb8(), rgb);
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).unwrap();
    }
    image
        .save(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
}

fn check_golden(name: &str, scene: &Scene) {
    let rgb = render_rgb8(scene);
    let path = golden_path(name);
    if std::env::var_os("OCTOBEAM_BLESS").is_some_and(|v| v != "0") {
        write_png(&path, &rgb);
        eprintln!("blessed {}", path.display());
        return;
    }
    let (width, height, golden) = read_png(&path);
    assert_eq!((width, height), (SIDE, SIDE), "{}", path.display());
    let mut beyond = 0;
    let mut largest = 0;
    for (got, want) in rgb.chunks_exact(3).zip(golden.chunks_exact(3)) {
        let diff = got
            .iter()
            .zip(want)
            .map(|(a, b)| a.abs_diff(*b))
            .max()
            .unwrap_or(0);
        largest = largest.max(diff);
        beyond += (diff > CHANNEL_TOLERANCE) as usize;
    }
    let allowed = (PIXEL_SHARE * (SIDE * SIDE) as f64).floor() as usize;
    if beyond > allowed {
        let failed =
            Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("golden/{name}-{SIDE}.png"));
        write_png(&failed, &rgb);
        panic!(
            "{name}: {beyond} pixels differ by more than {CHANNEL_TOLERANCE}/255 from {} \
             (at most {allowed} may; largest difference {largest}/255); the render is in {}. \
             If the change is intended, regenerate with OCTOBEAM_BLESS=1 cargo test --release --test golden",
            path.display(),
            failed.display()
        );
    }
}

#[test]
fn balls_4() {
    check_golden("balls-4", &common::load_spd("balls-4"));
}

#[test]
fn teapot_6() {
    check_golden("teapot-6", &common::load_spd("teapot-6"));
}

#[test]
fn default_scene() {
    check_golden("default", &Scene::default_scene());
}

/// The comparison itself can fail: a one-pixel shift of the image is far
/// beyond the tolerance.
#[test]
fn tolerance_catches_a_shifted_image() {
    let rgb = render_rgb8(&common::load_spd("teapot-6"));
    let row = 3 * SIDE as usize;
    let shifted: Vec<u8> = rgb[row..].iter().chain(&rgb[..row]).copied().collect();
    let beyond = rgb
        .chunks_exact(3)
        .zip(shifted.chunks_exact(3))
        .filter(|(a, b)| {
            a.iter()
                .zip(*b)
                .any(|(x, y)| x.abs_diff(*y) > CHANNEL_TOLERANCE)
        })
        .count();
    assert!(
        beyond as f64 > 4.0 * PIXEL_SHARE * (SIDE * SIDE) as f64,
        "{beyond}"
    );
}
