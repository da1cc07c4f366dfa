//! Camera navigation: orbit, zoom, pan and fly over a [`Camera`], in plain math.

use std::f64::consts::PI;

use glam::{DQuat, DVec3};

use crate::scene::Camera;

/// Closest the orbit comes to looking straight along the up vector, in radians. Keeps the view
/// direction from becoming parallel to `up`, which the camera model rejects.
const POLE_MARGIN: f64 = 0.01;

/// Nearest the eye may zoom to the look-at point, relative to the distance the scene's camera
/// had. Picked by gut feeling: close enough to inspect, far enough to keep a basis.
const MIN_DISTANCE_FRACTION: f64 = 1e-3;

/// The viewer's camera and the scene's camera it started from.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraController {
    camera: Camera,
    home: Camera,
}

impl CameraController {
    /// Starts at the scene's camera.
    pub fn new(home: Camera) -> Self {
        CameraController {
            camera: home.clone(),
            home,
        }
    }

    /// The current camera.
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// The scene's camera.
    pub fn home(&self) -> &Camera {
        &self.home
    }

    /// Whether the camera was moved away from the scene's.
    pub fn is_moved(&self) -> bool {
        self.camera != self.home
    }

    /// Back to the scene's camera.
    pub fn reset(&mut self) {
        self.camera = self.home.clone();
    }

    /// A reloaded scene's camera: when it differs from the previous file's camera the view jumps
    /// to it; otherwise a camera moved in the viewer is kept. Returns whether the view jumped.
    pub fn set_home(&mut self, home: Camera) -> bool {
        if home == self.home {
            return false;
        }
        self.home = home;
        self.reset();
        true
    }

    /// Distance from the eye to the look-at point.
    pub fn distance(&self) -> f64 {
        self.camera.eye.distance(self.camera.look_at)
    }

    /// The unit up hint.
    fn up(&self) -> DVec3 {
        self.camera.up.normalize()
    }

    /// Unit forward, right and true-up vectors of the current view.
    pub fn basis(&self) -> (DVec3, DVec3, DVec3) {
        let forward = (self.camera.look_at - self.camera.eye).normalize();
        // Right-handed: right = forward × up, as the renderer's camera.
        let right = forward.cross(self.up()).normalize();
        let up = right.cross(forward);
        (forward, right, up)
    }

    /// Orbits the eye around the look-at point: `yaw` radians around the up vector, then
    /// `pitch` radians towards the up vector's pole (clamped short of it). The distance to the
    /// look-at point is unchanged.
    pub fn orbit(&mut self, yaw: f64, pitch: f64) {
        if !(yaw.is_finite() && pitch.is_finite()) {
            return;
        }
        let up = self.up();
        let offset = self.camera.eye - self.camera.look_at;
        // Yaw: rotate the offset about the up axis.
        let offset = DQuat::from_axis_angle(up, yaw) * offset;
        // Pitch: rotate about the horizontal axis up × offset, which moves the offset away from
        // `up` for a positive angle (Rodrigues: v' = v cos φ + (a × v) sin φ, a × v ∥ −up).
        let theta = offset.normalize().dot(up).clamp(-1.0, 1.0).acos();
        let target = (theta - pitch).clamp(POLE_MARGIN, PI - POLE_MARGIN);
        let axis = up.cross(offset);
        let offset = if axis.length_squared() > 0.0 {
            DQuat::from_axis_angle(axis.normalize(), target - theta) * offset
        } else {
            offset
        };
        self.camera.eye = self.camera.look_at + offset;
    }

    /// Moves the eye towards the look-at point (`factor` < 1) or away from it (`factor` > 1).
    pub fn zoom(&mut self, factor: f64) {
        if !(factor.is_finite() && factor > 0.0) {
            return;
        }
        let offset = self.camera.eye - self.camera.look_at;
        let home_distance = self.home.eye.distance(self.home.look_at);
        let min = home_distance * MIN_DISTANCE_FRACTION;
        let distance = (offset.length() * factor).max(min);
        self.camera.eye = self.camera.look_at + offset.normalize() * distance;
    }

    /// Slides eye and look-at point together across the view: `dx` and `dy` are fractions of
    /// the view's height at the look-at distance (positive: right and up).
    pub fn pan(&mut self, dx: f64, dy: f64) {
        if !(dx.is_finite() && dy.is_finite()) {
            return;
        }
        let (_, right, up) = self.basis();
        let height = 2.0 * self.distance() * (self.camera.fov.to_radians() / 2.0).tan();
        let shift = (right * dx + up * dy) * height;
        self.camera.eye += shift;
        self.camera.look_at += shift;
    }

    /// Flies eye and look-at point together: `forward`, `right` and `up` are fractions of the
    /// distance to the look-at point.
    pub fn fly(&mut self, forward: f64, right: f64, up: f64) {
        if !(forward.is_finite() && right.is_finite() && up.is_finite()) {
            return;
        }
        let (f, r, u) = self.basis();
        let shift = (f * forward + r * right + u * up) * self.distance();
        self.camera.eye += shift;
        self.camera.look_at += shift;
    }

    /// The current camera as a block that can be pasted into a scene file.
    pub fn to_block(&self) -> String {
        camera_block(&self.camera)
    }
}

/// `camera { eye: (…), look_at: (…), up: (…), fov: N }` in the scene language.
pub fn camera_block(c: &Camera) -> String {
    let v = |v: DVec3| format!("({}, {}, {})", number(v.x), number(v.y), number(v.z));
    format!(
        "camera {{ eye: {}, look_at: {}, up: {}, fov: {} }}",
        v(c.eye),
        v(c.look_at),
        v(c.up),
        number(c.fov)
    )
}

/// A number with at most four decimals and no trailing zeros ("-12", "0.5", "3.1416").
fn number(x: f64) -> String {
    let s = format!("{x:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    match s {
        "-0" | "" => "0".to_owned(),
        s => s.to_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn controller() -> CameraController {
        CameraController::new(Camera {
            eye: DVec3::new(0.0, 4.0, -12.0),
            look_at: DVec3::new(0.0, 1.0, 0.0),
            up: DVec3::Y,
            fov: 26.23,
        })
    }

    #[test]
    fn orbit_keeps_the_distance_and_the_look_at_point() {
        let mut c = controller();
        let d = c.distance();
        for (yaw, pitch) in [
            (0.3, 0.0),
            (0.0, 0.4),
            (-1.0, -0.7),
            (2.0, 5.0),
            (0.0, -5.0),
        ] {
            c.orbit(yaw, pitch);
            assert!((c.distance() - d).abs() < 1e-9 * d, "{yaw} {pitch}");
            assert_eq!(c.camera().look_at, DVec3::new(0.0, 1.0, 0.0));
            // Never at the pole: the view direction stays off the up axis.
            let dir = (c.camera().look_at - c.camera().eye).normalize();
            assert!(dir.cross(DVec3::Y).length() > 0.5 * POLE_MARGIN);
        }
    }

    #[test]
    fn yaw_turns_around_the_up_axis() {
        let mut c = controller();
        c.orbit(PI / 2.0, 0.0);
        let eye = c.camera().eye;
        assert!((eye.y - 4.0).abs() < 1e-9);
        assert!(
            eye.z.abs() < 1e-9,
            "a quarter turn puts the eye on the x axis: {eye}"
        );
    }

    #[test]
    fn pitch_moves_towards_the_pole() {
        let mut c = controller();
        let before = c.camera().eye.y;
        c.orbit(0.0, 0.2);
        assert!(c.camera().eye.y > before);
    }

    #[test]
    fn zoom_scales_the_distance_and_stops_short_of_the_target() {
        let mut c = controller();
        let d = c.distance();
        c.zoom(0.5);
        assert!((c.distance() - d / 2.0).abs() < 1e-9);
        c.zoom(1e-9);
        assert!(c.distance() > 0.0);
        c.zoom(f64::NAN);
        c.zoom(-1.0);
        assert!(c.distance() > 0.0);
    }

    #[test]
    fn pan_and_fly_move_both_points() {
        let mut c = controller();
        let offset = c.camera().eye - c.camera().look_at;
        c.pan(0.1, -0.2);
        c.fly(0.5, 0.1, 0.0);
        assert!((c.camera().eye - c.camera().look_at - offset).length() < 1e-9);
        assert!(c.is_moved());
    }

    #[test]
    fn reset_and_reload_rules() {
        let mut c = controller();
        c.orbit(1.0, 0.0);
        c.reset();
        assert!(!c.is_moved());
        c.orbit(1.0, 0.0);
        // The same file camera: the moved camera stays.
        assert!(!c.set_home(controller().home().clone()));
        assert!(c.is_moved());
        // A new file camera: the view follows it.
        let mut moved = controller().home().clone();
        moved.fov = 40.0;
        assert!(c.set_home(moved.clone()));
        assert_eq!(c.camera(), &moved);
    }

    #[test]
    fn camera_block_is_scene_syntax() {
        let block = controller().to_block();
        assert_eq!(
            block,
            "camera { eye: (0, 4, -12), look_at: (0, 1, 0), up: (0, 1, 0), fov: 26.23 }"
        );
        let (_, compiled) = crate::compile_str("t.scene", &block);
        assert_eq!(compiled.scene.unwrap().camera, *controller().home());
    }
}
