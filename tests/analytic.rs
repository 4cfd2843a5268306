//! An analytic check of camera and intersection together: the pixels a lone
//! sphere covers.
//!
//! From an eye outside a sphere of radius `r` whose centre is at distance
//! `d`, a ray hits the sphere iff the angle between the ray and the
//! eye→centre direction is at most `alpha = asin(r / d)`. The test computes,
//! for every pixel centre, the ray direction with the camera formula of
//! `docs/design/nff-and-camera.md` (re-implemented here, independently of `octobeam::scene::Camera`)
//! and applies that condition; the renderer's first-hit pass
//! ([`octobeam::hits::pixel_hits`], brute force) must agree pixel by pixel.
//! Pixels whose centre ray is within `1e-12` (in cosine) of the silhouette
//! are too close to call and are excluded from the per-pixel comparison (in
//! practice there are none).
//!
//! The count is also checked against the silhouette's area on the plane at
//! distance 1, divided by the pixel area `pitch^2`: a disc of radius
//! `tan(alpha)` for a sphere straight ahead, `pi (tan(alpha) / pitch)^2`
//! pixels; for a sphere whose centre is `theta` off the view axis the
//! silhouette is an ellipse with semi-axes `sin(alpha) cos(alpha) / (cos^2
//! theta - sin^2 alpha)` and `sin(alpha) / sqrt(cos^2 theta - sin^2 alpha)`
//! (a cone cut by a plane). The lattice count of a region deviates from its
//! area by at most the order of its perimeter in pixels; the test allows 1 %
//! (the counts here, 4 000 to 18 000 pixels, come within 0.1 %), while
//! using `r / d` for `tan(alpha)` would be off by 1.6 to 33 %.

use octobeam::accel::AccelSpec;
use octobeam::math::Vec3;
use octobeam::sampling::SampleGrid;
use octobeam::scene::{nff, Camera, ParseOptions};
use octobeam::visibility::RayByRay;

/// A view written the way the test needs it.
struct View {
    from: Vec3,
    at: Vec3,
    up: Vec3,
    angle_degrees: f64,
    width: u32,
    height: u32,
}

/// The camera of `docs/design/nff-and-camera.md`, re-implemented: unit directions of pixel centres.
struct Lattice {
    d: Vec3,
    r: Vec3,
    u: Vec3,
    pitch: f64,
    width: u32,
    height: u32,
}

impl Lattice {
    fn new(v: &View) -> Lattice {
        let d = (v.at - v.from).normalize();
        let r = d.cross(v.up).normalize();
        let u = r.cross(d);
        let pitch = 2.0 * (v.angle_degrees.to_radians() / 2.0).tan() / (v.height - 1) as f64;
        Lattice {
            d,
            r,
            u,
            pitch,
            width: v.width,
            height: v.height,
        }
    }

    /// `normalize(d + (i - (W-1)/2) p r + ((H-1)/2 - j) p u)`.
    fn dir(&self, i: u32, j: u32) -> Vec3 {
        let x = (i as f64 - (self.width - 1) as f64 / 2.0) * self.pitch;
        let y = ((self.height - 1) as f64 / 2.0 - j as f64) * self.pitch;
        (self.d + self.r * x + self.u * y).normalize()
    }
}

fn nff_vec(v: Vec3) -> String {
    // `{:?}` prints the shortest text that reads back to the same f64.
    format!("{:?} {:?} {:?}", v.x, v.y, v.z)
}

/// Checks one lone sphere, entirely inside the image, against the closed
/// form and the silhouette's area. Returns the number of covered pixels.
fn check_lone_sphere(view: &View, centre: Vec3, radius: f64, what: &str) -> usize {
    let text = format!(
        "v from {} at {} up {} angle {:?} hither 1 resolution {} {}\ns {} {:?}\n",
        nff_vec(view.from),
        nff_vec(view.at),
        nff_vec(view.up),
        view.angle_degrees,
        view.width,
        view.height,
        nff_vec(centre),
        radius
    );
    let scene = nff::parse(text.as_bytes(), what, &ParseOptions::default()).unwrap();
    let brute = AccelSpec::Brute.build(&scene.objects);
    let camera = Camera::from_view(&scene.view).unwrap();
    let grid = SampleGrid::new(camera, 1, None);
    let hits = octobeam::hits::pixel_hits(&grid, &RayByRay { accel: &*brute });
    assert_eq!(hits.len(), (view.width * view.height) as usize);

    let lattice = Lattice::new(view);
    let to_centre = centre - view.from;
    let distance = to_centre.length();
    assert!(distance > radius, "{what}: the eye must be outside");
    let axis = to_centre / distance;
    let alpha = (radius / distance).asin();
    let cos_alpha = alpha.cos();

    let (mut expected, mut got, mut ambiguous) = (0usize, 0usize, 0usize);
    for j in 0..view.height {
        for i in 0..view.width {
            let dir = lattice.dir(i, j);
            let cos_angle = dir.dot(axis);
            let inside = cos_angle >= cos_alpha;
            let hit = hits[(j * view.width + i) as usize];
            expected += inside as usize;
            got += hit.is_some() as usize;
            if (cos_angle - cos_alpha).abs() < 1e-12 {
                ambiguous += 1;
                continue;
            }
            assert_eq!(
                hit.is_some(),
                inside,
                "{what}: pixel ({i}, {j}): renderer {hit:?}, closed form inside = {inside} \
                 (cos {cos_angle}, cos alpha {cos_alpha})"
            );
            if let Some(hit) = hit {
                assert_eq!(hit.object, 0);
                // The near root of |from + t dir - centre| = r.
                let along = dir.dot(to_centre);
                let t = along - (radius * radius - (distance * distance - along * along)).sqrt();
                assert!(
                    (hit.t - t).abs() <= 1e-9 * distance,
                    "{what}: pixel ({i}, {j}): t {} against {t}",
                    hit.t
                );
            }
        }
    }
    assert!(
        ambiguous <= 2,
        "{what}: {ambiguous} pixel centres on the silhouette"
    );
    assert!(
        got.abs_diff(expected) <= ambiguous,
        "{what}: {got} pixels hit, closed form {expected} ({ambiguous} too close to call)"
    );

    // The silhouette's area in pixels.
    let theta = lattice.d.dot(axis).clamp(-1.0, 1.0).acos();
    let (sin_a, cos_a) = alpha.sin_cos();
    let denominator = theta.cos().powi(2) - sin_a * sin_a;
    let (semi_major, semi_minor) = (sin_a * cos_a / denominator, sin_a / denominator.sqrt());
    let area = std::f64::consts::PI * semi_major * semi_minor / lattice.pitch.powi(2);
    if theta == 0.0 {
        let disc = std::f64::consts::PI * (alpha.tan() / lattice.pitch).powi(2);
        assert!((disc - area).abs() < 1e-9 * disc);
    }
    let relative = (expected as f64 - area).abs() / area;
    assert!(
        relative < 0.01,
        "{what}: {expected} pixels against an area of {area:.1} pixels ({:.2} %)",
        100.0 * relative
    );
    expected
}

#[test]
fn sphere_straight_ahead() {
    // Odd sides: the middle pixel looks straight at the centre.
    let view = View {
        from: Vec3::new(0.0, 0.0, 0.0),
        at: Vec3::new(0.0, 0.0, -1.0),
        up: Vec3::new(0.0, 1.0, 0.0),
        angle_degrees: 30.0,
        width: 201,
        height: 201,
    };
    let n = check_lone_sphere(&view, Vec3::new(0.0, 0.0, -10.0), 2.0, "straight ahead");
    assert!(n > 10_000, "{n}");
}

#[test]
fn sphere_straight_ahead_wide_angle() {
    // r / d = 1/2: the silhouette's radius on the screen is tan(30°) = 0.577,
    // 15 % more than r / d, so the asin matters.
    let view = View {
        from: Vec3::new(1.0, 2.0, 3.0),
        at: Vec3::new(1.0, 4.0, 3.0),
        up: Vec3::new(0.0, 0.0, 1.0),
        angle_degrees: 90.0,
        width: 150,
        height: 150,
    };
    let n = check_lone_sphere(&view, Vec3::new(1.0, 6.0, 3.0), 2.0, "wide angle");
    assert!(n > 4_000, "{n}");
}

#[test]
fn sphere_off_axis() {
    // A non-square image, an `up` not perpendicular to the view, and a sphere
    // about 5 degrees off the axis towards the upper right.
    let view = View {
        from: Vec3::new(0.5, -3.0, 1.25),
        at: Vec3::new(-1.0, 7.0, 2.0),
        up: Vec3::new(0.1, 0.4, 1.0),
        angle_degrees: 35.0,
        width: 240,
        height: 180,
    };
    let lattice = Lattice::new(&view);
    let towards = (lattice.d + lattice.r * 0.08 + lattice.u * 0.05).normalize();
    let centre = view.from + towards * 12.0;
    let n = check_lone_sphere(&view, centre, 1.5, "off axis");
    assert!(n > 3_000, "{n}");
}

#[test]
fn sphere_partly_outside_the_image() {
    // When the image edge cuts the silhouette only the per-pixel condition
    // applies (the area formula counts pixels outside the image).
    let view = View {
        from: Vec3::new(0.0, 0.0, 0.0),
        at: Vec3::new(0.0, 1.0, 0.0),
        up: Vec3::new(0.0, 0.0, 1.0),
        angle_degrees: 40.0,
        width: 64,
        height: 48,
    };
    let lattice = Lattice::new(&view);
    let centre = (lattice.d + lattice.r * 0.45).normalize() * 8.0;
    let text = format!(
        "v from 0 0 0 at 0 1 0 up 0 0 1 angle 40 resolution 64 48\ns {} 1.5\n",
        nff_vec(centre)
    );
    let scene = nff::parse(text.as_bytes(), "edge", &ParseOptions::default()).unwrap();
    let brute = AccelSpec::Brute.build(&scene.objects);
    let grid = SampleGrid::new(Camera::from_view(&scene.view).unwrap(), 1, None);
    let hits = octobeam::hits::pixel_hits(&grid, &RayByRay { accel: &*brute });
    let cos_alpha = (1.5f64 / 8.0).asin().cos();
    let axis = centre.normalize();
    let mut covered = 0;
    for j in 0..view.height {
        for i in 0..view.width {
            let inside = lattice.dir(i, j).dot(axis) >= cos_alpha;
            assert_eq!(hits[(j * view.width + i) as usize].is_some(), inside);
            covered += inside as usize;
        }
    }
    // The sphere reaches the right edge: some but not all of its disc shows.
    let right_column =
        (0..view.height).any(|j| hits[(j * view.width + view.width - 1) as usize].is_some());
    assert!(right_column && covered > 100);
}
