//! The NFF parser's errors: one test per [`ParseErrorKind`], plus degenerate
//! objects and the camera's own checks, each asserting the rendered message
//! `FILE:LINE:COL: ...` (the line, the column where it matters, and the words
//! that say what was expected and what was found). Lenient mode turns
//! degenerate objects into warnings naming their line. A fuzz-style property
//! test feeds random bytes, random truncations of real scenes and random
//! token substitutions: the parser never panics, and every error names a
//! position inside the input.
//!
//! [`every_kind_has_a_test`] matches on the kinds without a wildcard, so a
//! new kind does not compile until it has a case here.

use octobeam::accel::AccelSpec;
use octobeam::render::{self, RenderSettings};
use octobeam::scene::{nff, ParseError, ParseErrorKind, ParseOptions, Scene, DEFAULT_SCENE_NFF};
use octobeam::visibility::RayByRay;
use proptest::prelude::*;

const FILE: &str = "test.nff";

/// A valid camera on line 1.
const CAMERA: &str = "v from 0 0 5 at 0 0 0 up 0 1 0 angle 45 hither 1 resolution 8 8\n";

fn parse_with(text: &[u8], lenient: bool) -> Result<Scene, ParseError> {
    nff::parse(text, FILE, &ParseOptions { lenient })
}

/// Parses `text` strictly, expecting an error; returns it with its message.
fn error_of(text: &str) -> (ParseError, String) {
    match parse_with(text.as_bytes(), false) {
        Ok(scene) => panic!(
            "expected an error for {text:?}, parsed {} objects",
            scene.objects.len()
        ),
        Err(e) => {
            let message = e.to_string();
            (e, message)
        }
    }
}

/// Asserts that `text` fails at `line:column` with a message containing every
/// one of `words`, and returns the error's kind.
fn assert_error(text: &str, line: usize, column: usize, words: &[&str]) -> ParseErrorKind {
    let (e, message) = error_of(text);
    let prefix = format!("{FILE}:{line}:{column}: ");
    assert!(
        message.starts_with(&prefix),
        "message {message:?} should start with {prefix:?}"
    );
    assert_eq!((e.file.as_str(), e.line, e.column), (FILE, line, column));
    for word in words {
        assert!(
            message.contains(word),
            "message {message:?} should contain {word:?}"
        );
    }
    e.kind
}

// ---- one test per error kind ------------------------------------------------

#[test]
fn unexpected_end_in_a_truncated_file() {
    // The sphere lacks its z and radius; the end of input is on line 2, column 6.
    let kind = assert_error(
        &format!("{CAMERA}s 0 0"),
        2,
        6,
        &["expected sphere centre z", "found end of file"],
    );
    assert!(matches!(kind, ParseErrorKind::UnexpectedEnd { .. }));
    // A truncated material: the error points past the last token.
    let kind = assert_error(
        &format!("{CAMERA}f 1 1 1 0.5 0.5 10\n"),
        3,
        1,
        &["expected transmittance T", "end of file"],
    );
    assert!(matches!(kind, ParseErrorKind::UnexpectedEnd { .. }));
    // Truncated inside the camera.
    let kind = assert_error(
        "v from 0 0",
        1,
        11,
        &["expected 'from' point z", "end of file"],
    );
    assert!(matches!(kind, ParseErrorKind::UnexpectedEnd { .. }));
}

#[test]
fn not_a_number() {
    let kind = assert_error(
        &format!("{CAMERA}\ns 0 0 zero 1\n"),
        3,
        7,
        &["expected sphere centre z", "found 'zero'"],
    );
    assert!(matches!(kind, ParseErrorKind::NotANumber { .. }));
    // A keyword where a number belongs: a polygon with too few vertices
    // written runs into the next entity.
    let kind = assert_error(
        &format!("{CAMERA}p 3\n0 0 0\n1 0 0\ns 0 0 0 1\n"),
        5,
        1,
        &["expected polygon vertex x", "found 's'"],
    );
    assert!(matches!(kind, ParseErrorKind::NotANumber { .. }));
    let kind = assert_error(
        &format!("{CAMERA}p three\n"),
        2,
        3,
        &["expected polygon vertex count", "found 'three'"],
    );
    assert!(matches!(kind, ParseErrorKind::NotANumber { .. }));
}

#[test]
fn nan_and_infinity_are_not_finite() {
    for (token, column) in [
        ("NaN", 5),
        ("nan", 5),
        ("inf", 5),
        ("-infinity", 5),
        ("1e999", 5),
    ] {
        let kind = assert_error(
            &format!("{CAMERA}s 0 {token} 0 1\n"),
            2,
            column,
            &[
                "expected sphere centre y as a finite number",
                &format!("found '{token}'"),
            ],
        );
        assert!(matches!(kind, ParseErrorKind::NotFinite { .. }), "{token}");
    }
    let kind = assert_error(
        &format!("{CAMERA}l 1 2 3 1 inf 1\n"),
        2,
        11,
        &["expected light colour y as a finite number", "found 'inf'"],
    );
    assert!(matches!(kind, ParseErrorKind::NotFinite { .. }));
    let kind = assert_error(
        "v from 0 0 5 at 0 0 0 up 0 1 0 angle nan resolution 8 8\n",
        1,
        38,
        &["expected view angle in degrees as a finite number", "'nan'"],
    );
    assert!(matches!(kind, ParseErrorKind::NotFinite { .. }));
}

#[test]
fn counts_must_be_whole_numbers() {
    let kind = assert_error(
        &format!("{CAMERA}p 3.5\n"),
        2,
        3,
        &[
            "expected polygon vertex count as a whole number",
            "found '3.5'",
        ],
    );
    assert!(matches!(kind, ParseErrorKind::NotAnInteger { .. }));
    let kind = assert_error(
        &format!("{CAMERA}pp inf\n"),
        2,
        4,
        &["expected patch vertex count as a whole number", "'inf'"],
    );
    assert!(matches!(kind, ParseErrorKind::NotAnInteger { .. }));
    let kind = assert_error(
        "v from 0 0 5 at 0 0 0 up 0 1 0 angle 45 resolution 8.25 8\n",
        1,
        52,
        &["expected horizontal resolution as a whole number", "'8.25'"],
    );
    assert!(matches!(kind, ParseErrorKind::NotAnInteger { .. }));
}

#[test]
fn unknown_keyword() {
    let kind = assert_error(
        &format!("{CAMERA}s 0 0 0 1\n  sphere 0 0 0 1\n"),
        3,
        3,
        &["expected a keyword", "found unknown keyword 'sphere'"],
    );
    assert_eq!(kind, ParseErrorKind::UnknownKeyword("sphere".into()));
    // Keywords are case-sensitive.
    let kind = assert_error(
        &format!("{CAMERA}S 0 0 0 1\n"),
        2,
        1,
        &["unknown keyword 'S'"],
    );
    assert_eq!(kind, ParseErrorKind::UnknownKeyword("S".into()));
}

#[test]
fn extra_fields() {
    let kind = assert_error(
        &format!("{CAMERA}s 0 0 0 1 2\n"),
        2,
        11,
        &["expected a keyword", "found extra field '2'"],
    );
    assert_eq!(kind, ParseErrorKind::ExtraField("2".into()));
    // A fourth colour component of the background.
    let kind = assert_error(
        &format!("b 0.1 0.2 0.3 0.4\n{CAMERA}"),
        1,
        15,
        &["extra field '0.4'"],
    );
    assert_eq!(kind, ParseErrorKind::ExtraField("0.4".into()));
    // A light with a partial colour: the colour's y is missing.
    let kind = assert_error(
        &format!("{CAMERA}l 1 2 3 0.5\ns 0 0 0 1\n"),
        3,
        1,
        &["expected light colour y", "found 's'"],
    );
    assert!(matches!(kind, ParseErrorKind::NotANumber { .. }));
}

#[test]
fn negative_vertex_count() {
    let kind = assert_error(
        &format!("{CAMERA}\n\np -3\n"),
        4,
        3,
        &["expected a vertex count from 3 to", "found '-3'"],
    );
    assert!(matches!(kind, ParseErrorKind::BadVertexCount { .. }));
    for count in ["0", "1", "2"] {
        let kind = assert_error(
            &format!("{CAMERA}p {count}\n0 0 0\n"),
            2,
            3,
            &[&format!("found '{count}'")],
        );
        assert!(matches!(kind, ParseErrorKind::BadVertexCount { .. }));
    }
}

#[test]
fn absurd_vertex_count_errors_without_allocating() {
    // Rejected from the count alone, before any vertex is read.
    let kind = assert_error(
        &format!("{CAMERA}p 99999999999\n0 0 0\n"),
        2,
        3,
        &[
            &format!("expected a vertex count from 3 to {}", nff::MAX_VERTICES),
            "found '99999999999'",
        ],
    );
    assert!(matches!(kind, ParseErrorKind::BadVertexCount { .. }));
    let kind = assert_error(&format!("{CAMERA}pp 1e300\n"), 2, 4, &["found '1e300'"]);
    assert!(matches!(kind, ParseErrorKind::BadVertexCount { .. }));
    // The largest accepted count with no data behind it: the vertices are
    // read (and stored) only as they come, so this ends at the first missing one.
    let kind = assert_error(
        &format!("{CAMERA}p {}\n0 0 0\n", nff::MAX_VERTICES),
        4,
        1,
        &["expected polygon vertex x", "end of file"],
    );
    assert!(matches!(kind, ParseErrorKind::UnexpectedEnd { .. }));
}

#[test]
fn bad_resolution() {
    for (w, h, column, found) in [(0, 8, 52, "0"), (8, 0, 54, "0"), (70000, 8, 52, "70000")] {
        let kind = assert_error(
            &format!("v from 0 0 5 at 0 0 0 up 0 1 0 angle 45 resolution {w} {h}\n"),
            1,
            column,
            &[
                "expected a resolution from 1 to 65536",
                &format!("found '{found}'"),
            ],
        );
        assert!(matches!(kind, ParseErrorKind::BadResolution { .. }));
    }
    let kind = assert_error(
        "v from 0 0 5 at 0 0 0 up 0 1 0 angle 45 resolution -4 8\n",
        1,
        52,
        &["found '-4'"],
    );
    assert!(matches!(kind, ParseErrorKind::BadResolution { .. }));
}

#[test]
fn binary_garbage() {
    let mut bytes = CAMERA.as_bytes().to_vec();
    bytes.extend_from_slice(b"s 0 0 0 1\n\x89PNG\r\n\x1a\n\0\0\0\rIHDR");
    let e = parse_with(&bytes, false).unwrap_err();
    assert_eq!(e.kind, ParseErrorKind::Binary(0x89));
    assert_eq!((e.line, e.column), (3, 1));
    let message = e.to_string();
    assert!(message.starts_with("test.nff:3:1: "), "{message}");
    assert!(message.contains("expected NFF text, found binary data (byte 0x89)"));
    // A NUL byte in the middle of a number.
    let e = parse_with(b"v from 0 0\x005", false).unwrap_err();
    assert_eq!(e.kind, ParseErrorKind::Binary(0));
    assert_eq!((e.line, e.column), (1, 11));
    assert!(e.to_string().contains("byte 0x00"));
    // UTF-8 inside a comment is fine; outside it is not text NFF knows.
    let text = format!("# caf\u{e9} \u{2603}\n{CAMERA}s 0 0 0 1\n");
    assert!(parse_with(text.as_bytes(), false).is_ok());
    // So are bytes that are not UTF-8 at all (the tokens then are checked
    // one by one, not sliced from the whole input as text).
    let mut bytes = b"# latin-1 caf\xe9 \xff\n".to_vec();
    bytes.extend_from_slice(format!("{CAMERA}s 0 0 0 1\n").as_bytes());
    let scene = parse_with(&bytes, false).unwrap();
    assert_eq!(scene.objects.len(), 1);
    let e = parse_with(format!("{CAMERA}s 0 0 0 1\u{e9}\n").as_bytes(), false).unwrap_err();
    assert_eq!(e.kind, ParseErrorKind::Binary(0xc3));
    assert_eq!((e.line, e.column), (2, 10));
}

#[test]
fn duplicated_camera_field() {
    let kind = assert_error(
        "v\nfrom 0 0 5\nat 0 0 0\nup 0 1 0\nfrom 1 1 1\nangle 45\nresolution 8 8\n",
        5,
        1,
        &["expected the camera field 'from' once, found it twice"],
    );
    assert_eq!(kind, ParseErrorKind::DuplicateCameraField("from"));
    let kind = assert_error(
        "v from 0 0 5 at 0 0 0 up 0 1 0 angle 45 angle 30 resolution 8 8\n",
        1,
        41,
        &["'angle' once"],
    );
    assert_eq!(kind, ParseErrorKind::DuplicateCameraField("angle"));
}

#[test]
fn missing_camera_field() {
    // The error points at the 'v' that lacks the field.
    let kind = assert_error(
        "b 0 0 0\n  v from 0 0 5 at 0 0 0 up 0 1 0 resolution 8 8\ns 0 0 0 1\n",
        2,
        3,
        &["expected the camera field 'angle' in this 'v' entity, found it missing"],
    );
    assert_eq!(kind, ParseErrorKind::MissingCameraField("angle"));
    let kind = assert_error(
        "v from 0 0 5 at 0 0 0 up 0 1 0 angle 45\n",
        1,
        1,
        &["'resolution'"],
    );
    assert_eq!(kind, ParseErrorKind::MissingCameraField("resolution"));
    // Hither is optional.
    assert!(parse_with(
        b"v from 0 0 5 at 0 0 0 up 0 1 0 angle 45 resolution 8 8",
        false
    )
    .is_ok());
}

#[test]
fn camera_after_objects() {
    let kind = assert_error(
        "l 0 0 10\ns 0 0 0 1\nv from 0 0 5 at 0 0 0 up 0 1 0 angle 45 resolution 8 8\n",
        3,
        1,
        &["expected the camera ('v') before any object, found it after one"],
    );
    assert_eq!(kind, ParseErrorKind::CameraAfterObjects);
}

#[test]
fn second_camera() {
    let kind = assert_error(
        &format!("{CAMERA}s 0 0 0 1\n{CAMERA}"),
        3,
        1,
        &["expected one camera ('v'), found a second one"],
    );
    assert_eq!(kind, ParseErrorKind::SecondCamera);
}

#[test]
fn missing_camera() {
    // Reported at the end of the input.
    let kind = assert_error(
        "b 0 0 0\nl 0 0 10\ns 0 0 0 1\n",
        4,
        1,
        &["expected a camera ('v') in the file, found none"],
    );
    assert_eq!(kind, ParseErrorKind::NoCamera);
    let kind = assert_error("", 1, 1, &["found none"]);
    assert_eq!(kind, ParseErrorKind::NoCamera);
    let kind = assert_error("# only a comment", 1, 17, &["found none"]);
    assert_eq!(kind, ParseErrorKind::NoCamera);
}

/// The camera's checks, reported at its `v`.
#[test]
fn camera_from_equal_to_at() {
    let kind = assert_error(
        "\nv from 1 2 3 at 1 2 3 up 0 0 1 angle 45 resolution 8 8\n",
        2,
        1,
        &["expected a camera with 'from' different from 'at', found both equal"],
    );
    assert!(matches!(kind, ParseErrorKind::Camera(_)));
}

#[test]
fn camera_up_parallel_to_view() {
    for up in ["0 0 1", "0 0 -3", "0 0 0"] {
        let kind = assert_error(
            &format!("# view\nv from 0 0 5 at 0 0 0 up {up} angle 45 resolution 8 8\n"),
            2,
            1,
            &["expected an 'up' vector not parallel to the view direction, found a parallel one"],
        );
        assert!(matches!(kind, ParseErrorKind::Camera(_)), "up {up}");
    }
}

#[test]
fn camera_angle_zero_and_180() {
    for angle in ["0", "180", "-10", "270"] {
        let kind = assert_error(
            &format!("v from 0 0 5 at 0 0 0 up 0 1 0 angle {angle} resolution 8 8\n"),
            1,
            1,
            &[
                "expected an angle strictly between 0 and 180 degrees",
                &format!("found {angle}"),
            ],
        );
        assert!(matches!(kind, ParseErrorKind::Camera(_)), "angle {angle}");
    }
    // Just inside the range is fine.
    for angle in ["0.001", "179.9"] {
        let text = format!("v from 0 0 5 at 0 0 0 up 0 1 0 angle {angle} resolution 8 8\n");
        assert!(parse_with(text.as_bytes(), false).is_ok(), "angle {angle}");
    }
}

#[test]
fn camera_zero_resolution() {
    // In a file a zero side is a bad resolution field ...
    let kind = assert_error(
        "v from 0 0 5 at 0 0 0 up 0 1 0 angle 45 resolution 0 0\n",
        1,
        52,
        &["expected a resolution from 1 to", "found '0'"],
    );
    assert!(matches!(kind, ParseErrorKind::BadResolution { .. }));
    // ... and the camera itself refuses a zero size asked for another way.
    let scene = parse_with(CAMERA.as_bytes(), false).unwrap();
    let e = octobeam::scene::Camera::new(&scene.view, 0, 8).unwrap_err();
    assert_eq!(
        e.to_string(),
        "expected a resolution of at least 1x1, found 0x8"
    );
}

// ---- degenerate objects -------------------------------------------------------

#[test]
fn zero_radius_sphere() {
    let kind = assert_error(
        &format!("{CAMERA}s 1 1 1 1\n s 0 0 0 0\n"),
        3,
        2,
        &["expected a non-degenerate sphere, found zero radius"],
    );
    assert_eq!(
        kind,
        ParseErrorKind::Degenerate {
            what: "sphere",
            defect: "zero radius"
        }
    );
    // Negative zero too.
    let kind = assert_error(&format!("{CAMERA}s 0 0 0 -0\n"), 2, 1, &["zero radius"]);
    assert!(matches!(kind, ParseErrorKind::Degenerate { .. }));
}

#[test]
fn spheres_and_cones_too_small_for_their_quadratic() {
    // The square of the radius must stay a normal number.
    assert_eq!(octobeam::scene::nff::MIN_RADIUS, 1e-150);
    let sphere = "expected a non-degenerate sphere, found a radius of magnitude below 1e-150";
    for radius in ["1e-151", "-9.99e-151", "1e-200", "4e-324"] {
        assert_error(&format!("{CAMERA}s 0 0 0 {radius}\n"), 2, 1, &[sphere]);
    }
    let cone = "expected a non-degenerate cone, found radii of magnitude below 1e-150";
    for (base, apex) in [("1e-151", "0"), ("0", "-1e-151"), ("1e-200", "1e-160")] {
        let text = format!("{CAMERA}c\n0 0 0 {base}\n0 0 1 {apex}\n");
        assert_error(&text, 2, 1, &[cone]);
    }
    for radius in ["1e-150", "-1e-150", "1e-100"] {
        let text = format!("{CAMERA}s 0 0 0 {radius}\n");
        assert!(
            parse_with(text.as_bytes(), false).is_ok(),
            "radius {radius}"
        );
        let text = format!("{CAMERA}c\n0 0 0 {radius}\n0 0 1 0\n");
        assert!(
            parse_with(text.as_bytes(), false).is_ok(),
            "cone radius {radius}"
        );
    }
}

#[test]
fn zero_area_polygon() {
    // Collinear vertices.
    let kind = assert_error(
        &format!("{CAMERA}p 3\n0 0 0\n1 1 1\n2 2 2\n"),
        2,
        1,
        &["expected a non-degenerate polygon, found zero area"],
    );
    assert!(matches!(kind, ParseErrorKind::Degenerate { .. }));
    // All vertices equal, in a patch.
    let kind = assert_error(
        &format!("{CAMERA}s 0 0 0 1\npp 3\n1 1 1 0 0 1\n1 1 1 0 0 1\n1 1 1 0 0 1\n"),
        3,
        1,
        &["expected a non-degenerate patch, found zero area"],
    );
    assert!(matches!(kind, ParseErrorKind::Degenerate { .. }));
    // A patch with a zero vertex normal.
    let kind = assert_error(
        &format!("{CAMERA}pp 3\n0 0 0 0 0 1\n1 0 0 0 0 0\n0 1 0 0 0 1\n"),
        2,
        1,
        &["expected a non-degenerate patch, found a zero vertex normal"],
    );
    assert!(matches!(kind, ParseErrorKind::Degenerate { .. }));
}

#[test]
fn degenerate_cones() {
    let kind = assert_error(
        &format!("{CAMERA}\nc 1 2 3 0.5 1 2 3 0.25\n"),
        3,
        1,
        &["expected a non-degenerate cone, found base equal to apex"],
    );
    assert_eq!(
        kind,
        ParseErrorKind::Degenerate {
            what: "cone",
            defect: "base equal to apex"
        }
    );
    let kind = assert_error(
        &format!("{CAMERA}c 0 0 0 0\n0 0 1 0\n"),
        2,
        1,
        &["cone, found both radii zero"],
    );
    assert!(matches!(kind, ParseErrorKind::Degenerate { .. }));
    let kind = assert_error(
        &format!("{CAMERA}c 0 0 0 1 0 0 1 -1\n"),
        2,
        1,
        &["cone, found radii of opposite signs"],
    );
    assert!(matches!(kind, ParseErrorKind::Degenerate { .. }));
}

#[test]
fn lenient_mode_skips_degenerate_objects_with_warnings() {
    let text = format!(
        "{CAMERA}s 0 0 0 1\ns 0 0 0 0\np 3\n0 0 0\n1 0 0\n2 0 0\n  c 1 1 1 1 1 1 1 1\npp 3\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n"
    );
    // Strict: the first defect is an error.
    assert!(parse_with(text.as_bytes(), false).is_err());
    let scene = parse_with(text.as_bytes(), true).expect("lenient parse");
    assert_eq!(scene.objects.len(), 2, "the sphere and the patch remain");
    assert_eq!(scene.object_material.len(), 2);
    assert_eq!(
        scene.warnings,
        vec![
            "test.nff:3:1: warning: skipped a degenerate sphere (zero radius)".to_string(),
            "test.nff:4:1: warning: skipped a degenerate polygon (zero area)".to_string(),
            "test.nff:8:3: warning: skipped a degenerate cone (base equal to apex)".to_string(),
        ]
    );
    // Lenient mode still rejects malformed text.
    let e = parse_with(format!("{CAMERA}s 0 0 0 0 zero\n").as_bytes(), true).unwrap_err();
    assert_eq!(e.kind, ParseErrorKind::UnknownKeyword("zero".into()));
    // And a clean file has no warnings.
    let scene = parse_with(DEFAULT_SCENE_NFF.as_bytes(), true).unwrap();
    assert!(scene.warnings.is_empty());
}

// ---- every kind covered ---------------------------------------------------------

/// One input per kind; the `match` has no wildcard, so adding a kind to the
/// parser breaks this test's compilation until the kind has a case.
#[test]
fn every_kind_has_a_test() {
    let cases = [
        format!("{CAMERA}s 0 0"),
        format!("{CAMERA}s a 0 0 1"),
        format!("{CAMERA}s nan 0 0 1"),
        format!("{CAMERA}p 3.5"),
        format!("{CAMERA}x"),
        format!("{CAMERA}s 0 0 0 1 1"),
        format!("{CAMERA}p 99999999999"),
        "v from 0 0 5 at 0 0 0 up 0 1 0 angle 45 resolution 0 8".to_string(),
        format!("{CAMERA}\u{1}"),
        "v from 0 0 5 from 0 0 5".to_string(),
        "v from 0 0 5 at 0 0 0 up 0 1 0 resolution 8 8".to_string(),
        "s 0 0 0 1\nv from 0 0 5 at 0 0 0 up 0 1 0 angle 45 resolution 8 8".to_string(),
        format!("{CAMERA}{CAMERA}"),
        "s 0 0 0 1".to_string(),
        "v from 0 0 5 at 0 0 5 up 0 1 0 angle 45 resolution 8 8".to_string(),
        format!("{CAMERA}s 0 0 0 0"),
        format!("{CAMERA}s 1e200 0 0 1"),
    ];
    let mut seen = std::collections::BTreeSet::new();
    for text in &cases {
        let (e, _) = error_of(text);
        let name = match e.kind {
            ParseErrorKind::UnexpectedEnd { .. } => "UnexpectedEnd",
            ParseErrorKind::NotANumber { .. } => "NotANumber",
            ParseErrorKind::NotFinite { .. } => "NotFinite",
            ParseErrorKind::TooLarge { .. } => "TooLarge",
            ParseErrorKind::NotAnInteger { .. } => "NotAnInteger",
            ParseErrorKind::UnknownKeyword(_) => "UnknownKeyword",
            ParseErrorKind::ExtraField(_) => "ExtraField",
            ParseErrorKind::BadVertexCount { .. } => "BadVertexCount",
            ParseErrorKind::BadResolution { .. } => "BadResolution",
            ParseErrorKind::Binary(_) => "Binary",
            ParseErrorKind::DuplicateCameraField(_) => "DuplicateCameraField",
            ParseErrorKind::MissingCameraField(_) => "MissingCameraField",
            ParseErrorKind::CameraAfterObjects => "CameraAfterObjects",
            ParseErrorKind::SecondCamera => "SecondCamera",
            ParseErrorKind::NoCamera => "NoCamera",
            ParseErrorKind::Camera(_) => "Camera",
            ParseErrorKind::Degenerate { .. } => "Degenerate",
        };
        assert!(seen.insert(name), "two cases give {name}");
    }
    assert_eq!(seen.len(), cases.len());
}

// ---- never panics -----------------------------------------------------------------

fn spd_scene(name: &str) -> Vec<u8> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenes/{name}.nff"));
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Parses arbitrary bytes; an error must name a position inside the input
/// (a line that exists, or the end).
fn parse_never_panics(bytes: &[u8], lenient: bool) -> Option<Scene> {
    match parse_with(bytes, lenient) {
        Ok(scene) => Some(scene),
        Err(e) => {
            let lines = bytes.iter().filter(|&&b| b == b'\n').count() + 1;
            assert!(
                e.line >= 1 && e.line <= lines,
                "line {} of {lines}: {e}",
                e.line
            );
            assert!(e.column >= 1, "{e}");
            assert!(
                e.to_string()
                    .starts_with(&format!("{FILE}:{}:{}: ", e.line, e.column)),
                "{e}"
            );
            None
        }
    }
}

/// Renders a parsed scene tiny, to check that whatever parses also renders.
fn render_tiny(scene: &Scene) {
    let brute = AccelSpec::Brute.build(&scene.objects);
    let mut settings = RenderSettings::for_scene(scene);
    (settings.width, settings.height) = (3, 2);
    let out = render::render(
        scene,
        &*brute,
        &RayByRay { accel: &*brute },
        &settings,
        &|| {},
    )
    .expect("a parsed scene has a valid camera");
    assert_eq!(out.image.pixels.len(), 6);
}

#[test]
fn every_truncation_of_the_default_scene() {
    let text = DEFAULT_SCENE_NFF.as_bytes();
    let mut parsed = 0;
    for end in 0..=text.len() {
        if let Some(scene) = parse_never_panics(&text[..end], false) {
            render_tiny(&scene);
            parsed += 1;
        }
    }
    // At least the whole file and the prefixes that end after complete entities.
    assert!(parsed >= 1);
}

/// Tokens to splice into scenes: numbers of every shape, keywords, junk.
const TOKENS: &[&str] = &[
    "0",
    "-0",
    "1",
    "-1",
    "3",
    "2.5",
    "1e-300",
    "1e300",
    "1e999",
    "nan",
    "inf",
    "-inf",
    "v",
    "b",
    "l",
    "f",
    "c",
    "s",
    "p",
    "pp",
    "#",
    "from",
    "at",
    "up",
    "angle",
    "hither",
    "resolution",
    "99999999999",
    "0x10",
    "+",
    "-",
    ".",
    "e",
    "\n",
    "\u{0}",
    "\u{ff}",
];

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        parse_never_panics(&bytes, false);
        parse_never_panics(&bytes, true);
    }

    #[test]
    fn random_printable_text_never_panics(text in "[ -~\n]{0,300}") {
        let with_camera = format!("{CAMERA}{text}");
        for bytes in [text.as_bytes(), with_camera.as_bytes()] {
            if let Some(scene) = parse_never_panics(bytes, true) {
                render_tiny(&scene);
            }
        }
    }

    #[test]
    fn random_truncations_of_real_scenes_never_panic(
        scene in prop::sample::select(vec!["teapot-6", "rings-7", "gears-4"]),
        fraction in 0.0f64..1.0,
    ) {
        let bytes = spd_scene(scene);
        let end = ((bytes.len() as f64 * fraction) as usize).min(bytes.len());
        parse_never_panics(&bytes[..end], false);
    }

    #[test]
    fn random_token_substitutions_never_panic(
        edits in proptest::collection::vec((any::<prop::sample::Index>(), prop::sample::select(TOKENS)), 1..6),
        lenient in any::<bool>(),
    ) {
        let mut tokens: Vec<String> = DEFAULT_SCENE_NFF
            .lines()
            .filter(|line| !line.starts_with('#'))
            .flat_map(str::split_whitespace)
            .map(str::to_string)
            .collect();
        for (at, token) in edits {
            let i = at.index(tokens.len());
            tokens[i] = token.to_string();
        }
        // One token a line, so a spliced '#' comments out only itself.
        let text = tokens.join("\n");
        if let Some(scene) = parse_never_panics(text.as_bytes(), lenient) {
            render_tiny(&scene);
        }
    }
}
