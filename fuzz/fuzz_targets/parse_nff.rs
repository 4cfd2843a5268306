//! Fuzzes the NFF parser and what follows a successful parse: any bytes
//! either fail with an error naming a position inside the input, or give
//! a scene whose default method builds and renders a few pixels.
//!
//! `cargo fuzz run parse_nff -s none` (stable Rust: no sanitizer), with the
//! corpus seeded from the SPD scenes by `fuzz/seed-corpus.sh`.
#![no_main]

use libfuzzer_sys::fuzz_target;
use octobeam::method::{Method, MethodName};
use octobeam::render::{self, RenderSettings};
use octobeam::scene::{nff, ParseOptions};

fuzz_target!(|bytes: &[u8]| {
    for lenient in [false, true] {
        let options = ParseOptions { lenient };
        match nff::parse(bytes, "<fuzz>", &options) {
            Err(e) => {
                let lines = bytes.split(|&b| b == b'\n').count();
                assert!(e.line >= 1 && e.line <= lines.max(1), "{e}");
            }
            Ok(scene) => {
                let method = Method::of(MethodName::DEFAULT).build(&scene.objects);
                let settings = RenderSettings {
                    width: 4,
                    height: 3,
                    max_depth: 2,
                    ..RenderSettings::for_scene(&scene)
                };
                // A camera the scene's view cannot make is an error, not a panic.
                let _ = render::render(&scene, method.accel(), &method, &settings, &|| {});
            }
        }
    }
});
