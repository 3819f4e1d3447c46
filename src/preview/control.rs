//! The preview's state machine, with no window in it: camera orbit/pan/zoom, key → action,
//! what each input does to the accumulation (restart, rebuild, resize, pause), and the pass
//! size chosen from measured pass times. The window shell (`window.rs`) only translates winit
//! events into [`Input`]s and carries out the [`Effect`]s, so everything here is unit-tested.

use crate::integrator::{validate, Estimator, Integrator, Strategy};
use crate::render::{DISPATCH_SPP, MAX_PASS_SPP};
use crate::sampler::SamplerKind;
use crate::scene::Camera;
use glam::Vec3;

// Camera controller

/// Radians of orbit per pixel of mouse drag.
pub const ORBIT_RADIANS_PER_PIXEL: f32 = 0.01;
/// Distance factor per wheel step (one line; towards the target when scrolling up).
pub const ZOOM_PER_STEP: f32 = 0.9;
/// The orbit stops this far short of the poles, so that "up" stays defined.
const PITCH_LIMIT: f32 = std::f32::consts::FRAC_PI_2 - 0.01;

/// An orbit camera around a target point: yaw about the scene camera's up vector, pitch towards
/// it, a distance, and the target that pans. Until it is moved it gives back the scene camera
/// unchanged, so an unmoved preview renders exactly what `render` does.
#[derive(Clone, Debug)]
pub struct OrbitCamera {
    original: Camera,
    pub target: Vec3,
    pub distance: f32,
    pub yaw: f32,
    pub pitch: f32,
    /// The frame yaw and pitch are measured in: `up`, and `back` (target → eye at yaw 0).
    up: Vec3,
    back: Vec3,
    initial_distance: f32,
    moved: bool,
}

impl OrbitCamera {
    /// Orbits around the point `focus` projects to on the view axis of `camera` (at least
    /// `min_distance` ahead of it); `focus` is usually the scene's centre.
    pub fn new(camera: &Camera, focus: Vec3, min_distance: f32) -> Self {
        let ahead = (focus - camera.position).dot(camera.forward);
        let distance = ahead.max(min_distance).max(1e-4);
        OrbitCamera {
            original: camera.clone(),
            target: camera.position + camera.forward * distance,
            distance,
            yaw: 0.0,
            pitch: 0.0,
            up: camera.up,
            back: -camera.forward,
            initial_distance: distance,
            moved: false,
        }
    }

    /// The camera to render with.
    pub fn camera(&self) -> Camera {
        if !self.moved {
            return self.original.clone();
        }
        let side = self.up.cross(self.back);
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        let dir = cp * (cy * self.back + sy * side) + sp * self.up;
        let mut cam = Camera::look_at(
            self.target + self.distance * dir,
            self.target,
            self.up,
            self.original.yfov,
        );
        cam.name = self.original.name.clone();
        cam.aspect_ratio = self.original.aspect_ratio;
        cam.znear = self.original.znear;
        cam
    }

    /// Turns around the target by a mouse drag of (`dx`, `dy`) pixels.
    pub fn orbit(&mut self, dx: f32, dy: f32) {
        self.yaw -= dx * ORBIT_RADIANS_PER_PIXEL;
        self.pitch = (self.pitch + dy * ORBIT_RADIANS_PER_PIXEL).clamp(-PITCH_LIMIT, PITCH_LIMIT);
        self.moved = true;
    }

    /// Moves the target in the image plane so that the point under the cursor follows a drag of
    /// (`dx`, `dy`) pixels in a view `view_height` pixels high.
    pub fn pan(&mut self, dx: f32, dy: f32, view_height: u32) {
        let cam = self.camera();
        let per_pixel =
            2.0 * self.distance * (0.5 * self.original.yfov).tan() / view_height.max(1) as f32;
        self.target += (-dx * cam.right() + dy * cam.up) * per_pixel;
        self.moved = true;
    }

    /// Moves towards (positive `steps`) or away from the target by wheel steps.
    pub fn zoom(&mut self, steps: f32) {
        self.distance = (self.distance * ZOOM_PER_STEP.powf(steps)).max(1e-4);
        self.moved = true;
    }

    /// Back to the scene camera.
    pub fn reset(&mut self) {
        let original = self.original.clone();
        let focus = original.position + original.forward * self.initial_distance;
        *self = OrbitCamera::new(&original, focus, 0.0);
    }

    pub fn moved(&self) -> bool {
        self.moved
    }
}

// Keys

/// What a key does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Action {
    NextSampler,
    NextIntegrator,
    NextStrategy,
    /// Save the current image as PNG and EXR, as `render` writes them.
    Save,
    /// Drop the samples so far and start again.
    Reset,
    /// Back to the scene's camera.
    ResetView,
    ExposureUp,
    ExposureDown,
    /// Show or hide the statistics overlay.
    ToggleOverlay,
    Quit,
}

/// The keys, as the README lists them: (key, action, what it does).
pub const KEYS: &[(&str, Action, &str)] = &[
    ("s", Action::NextSampler, "next sampler"),
    ("i", Action::NextIntegrator, "next integrator"),
    (
        "m",
        Action::NextStrategy,
        "next strategy (direct, irradiance)",
    ),
    ("p", Action::Save, "save PNG + EXR"),
    ("r", Action::Reset, "restart the accumulation"),
    ("c", Action::ResetView, "back to the scene camera"),
    ("+", Action::ExposureUp, "exposure +½ stop"),
    ("-", Action::ExposureDown, "exposure −½ stop"),
    (
        "h",
        Action::ToggleOverlay,
        "show or hide the statistics overlay",
    ),
    ("q", Action::Quit, "quit (also Escape)"),
];

/// The action of a key, by the text it types (case-insensitive) or `"Escape"`.
pub fn action_for_key(key: &str) -> Option<Action> {
    if key == "Escape" {
        return Some(Action::Quit);
    }
    let lower = key.to_lowercase();
    let key = if lower == "=" { "+" } else { lower.as_str() };
    KEYS.iter().find(|(k, _, _)| *k == key).map(|(_, a, _)| *a)
}

// Inputs and their effects

/// What the window shell reports, already in pixels and wheel steps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Input {
    Orbit {
        dx: f32,
        dy: f32,
    },
    Pan {
        dx: f32,
        dy: f32,
    },
    Zoom {
        steps: f32,
    },
    Key(Action),
    /// The window's inner size; 0×0 when minimised.
    Resize {
        width: u32,
        height: u32,
    },
    Minimized(bool),
}

/// What the shell must do after an input.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Effect {
    Nothing,
    /// Redraw the display only (exposure, a resize of a fixed-size preview).
    Redraw,
    /// Same kernel, new camera or a reset: clear the accumulation.
    Restart,
    /// Another sampler, integrator or strategy: a new kernel, from sample 0.
    Rebuild,
    /// A new accumulator at this size, from sample 0.
    Resize {
        width: u32,
        height: u32,
    },
    Save,
    Quit,
}

/// Samples per pixel planned for samplers that need a total (stratified, LHS) when the preview
/// runs without `--spp`; sampling stops there.
pub const INTERACTIVE_PLAN_SPP: u64 = 1024;

/// The preview's state: the view, what is sampled and how, the image size and whether sampling
/// runs.
#[derive(Clone, Debug)]
pub struct PreviewState {
    pub view: OrbitCamera,
    pub sampler: SamplerKind,
    pub estimator: Estimator,
    /// The accumulator's size.
    pub width: u32,
    pub height: u32,
    /// Keep the accumulator at its size whatever the window does (a fixed `--spp` run, which
    /// must give `render`'s image).
    pub fixed_size: bool,
    pub minimized: bool,
    pub exposure: f32,
    /// `--spp`: stop there.
    pub spp: Option<u64>,
    /// The scene has area lights, so the direct and irradiance integrators apply.
    pub lights: bool,
    /// Draw the statistics overlay into the displayed frame (not into saved images).
    pub overlay: bool,
}

impl PreviewState {
    /// Samples per pixel after which sampling stops, if any.
    pub fn planned_spp(&self) -> Option<u64> {
        self.spp
            .or(self.sampler.needs_total().then_some(INTERACTIVE_PLAN_SPP))
    }

    /// Whether passes should run now (not minimised, not yet at the planned count).
    pub fn sampling(&self, spp_done: u64) -> bool {
        !self.minimized && self.planned_spp().is_none_or(|n| spp_done < n)
    }

    /// Applies `input` and says what the shell must do.
    pub fn handle(&mut self, input: Input) -> Effect {
        match input {
            Input::Orbit { dx, dy } => {
                self.view.orbit(dx, dy);
                Effect::Restart
            }
            Input::Pan { dx, dy } => {
                self.view.pan(dx, dy, self.height);
                Effect::Restart
            }
            Input::Zoom { steps } => {
                self.view.zoom(steps);
                Effect::Restart
            }
            Input::Minimized(m) => {
                self.minimized = m;
                Effect::Nothing
            }
            Input::Resize { width, height } => {
                if width == 0 || height == 0 {
                    self.minimized = true;
                    return Effect::Nothing;
                }
                self.minimized = false;
                if self.fixed_size || (width, height) == (self.width, self.height) {
                    return Effect::Redraw;
                }
                self.width = width;
                self.height = height;
                Effect::Resize { width, height }
            }
            Input::Key(action) => self.key(action),
        }
    }

    fn key(&mut self, action: Action) -> Effect {
        match action {
            Action::NextSampler => {
                self.sampler = next(SamplerKind::ALL, self.sampler);
                Effect::Rebuild
            }
            Action::NextIntegrator => {
                if !self.lights {
                    return Effect::Nothing;
                }
                let integrator = next(Integrator::ALL, self.estimator.integrator);
                // Keep the strategy where the new integrator takes it, else its default.
                let strategy = match validate(integrator, self.estimator.strategy) {
                    Ok(()) => self.estimator.strategy,
                    Err(_) => Strategy::default(),
                };
                self.estimator = Estimator {
                    integrator,
                    strategy,
                };
                Effect::Rebuild
            }
            Action::NextStrategy => {
                let i = self.estimator.integrator;
                let mut s = self.estimator.strategy;
                for _ in 0..Strategy::ALL.len() {
                    s = next(Strategy::ALL, s);
                    if validate(i, s).is_ok() {
                        break;
                    }
                }
                if s == self.estimator.strategy {
                    return Effect::Nothing;
                }
                self.estimator.strategy = s;
                Effect::Rebuild
            }
            Action::Save => Effect::Save,
            Action::Reset => Effect::Restart,
            Action::ResetView => {
                let was_moved = self.view.moved();
                self.view.reset();
                if was_moved {
                    Effect::Restart
                } else {
                    Effect::Nothing
                }
            }
            Action::ExposureUp => {
                self.exposure += 0.5;
                Effect::Redraw
            }
            Action::ExposureDown => {
                self.exposure -= 0.5;
                Effect::Redraw
            }
            Action::ToggleOverlay => {
                self.overlay = !self.overlay;
                Effect::Redraw
            }
            Action::Quit => Effect::Quit,
        }
    }
}

/// The element after `current` in `all`, wrapping round.
fn next<T: Copy + PartialEq>(all: &[T], current: T) -> T {
    let i = all.iter().position(|&x| x == current).unwrap_or(0);
    all[(i + 1) % all.len()]
}

// Pass size

/// One piece of sampling work: `spp` samples per pixel over `rows` rows of the image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Pass {
    pub spp: u32,
    pub rows: u32,
}

/// Sizes the work of one frame so that it takes about `budget` seconds, from the measured time
/// per sample per pixel per row (an exponential average, so one slow pass does not halve the
/// next). Where a sample per pixel of the whole image fits the budget, passes cover every row
/// and their samples per pixel are whole dispatches from 8 on ([`DISPATCH_SPP`], so that they
/// split into `render`'s dispatches), powers of two below; where it does not (lavapipe, large
/// windows), the smallest pass is run as tiles of rows. Work grows at most ×2 per pass.
#[derive(Clone, Debug)]
pub struct PassSizer {
    budget: f64,
    min_spp: u32,
    height: u32,
    pass: Pass,
    seconds_per_unit: Option<f64>,
}

impl PassSizer {
    /// `min_spp` is the fewest samples per pixel of a pass (1, or [`DISPATCH_SPP`] to keep every
    /// pass whole dispatches); `height` the image's rows. The first pass is small: 8 rows.
    pub fn new(budget_seconds: f64, min_spp: u32, height: u32) -> Self {
        let min_spp = min_spp.clamp(1, MAX_PASS_SPP);
        let height = height.max(1);
        PassSizer {
            budget: budget_seconds.max(1e-4),
            min_spp,
            height,
            pass: Pass {
                spp: min_spp,
                rows: height.min(8),
            },
            seconds_per_unit: None,
        }
    }

    /// The next piece of work.
    pub fn next(&self) -> Pass {
        self.pass
    }

    /// The measured time of `pass`.
    pub fn record(&mut self, pass: Pass, seconds: f64) {
        let units = pass.spp as f64 * pass.rows as f64;
        if units == 0.0 || !(seconds.is_finite() && seconds > 0.0) {
            return;
        }
        let t = seconds / units;
        let avg = match self.seconds_per_unit {
            Some(a) => 0.5 * a + 0.5 * t,
            None => t,
        };
        self.seconds_per_unit = Some(avg);
        let current = self.pass.spp as f64 * self.pass.rows as f64;
        self.pass = self.fit((self.budget / avg).min(2.0 * current));
    }

    /// The image is now `new_width`×`new_height` instead of `old_width` wide: a row costs in
    /// proportion to its width.
    pub fn rescale(&mut self, old_width: u32, new_width: u32, new_height: u32) {
        self.height = new_height.max(1);
        match self.seconds_per_unit.as_mut() {
            Some(a) => {
                *a *= new_width.max(1) as f64 / old_width.max(1) as f64;
                let units = self.budget / *a;
                self.pass = self.fit(units);
            }
            None => self.pass.rows = self.pass.rows.min(self.height),
        }
    }

    /// The pass for `units` (samples per pixel × rows) of work.
    fn fit(&self, units: f64) -> Pass {
        let whole = units / self.height as f64;
        if whole >= self.min_spp as f64 {
            Pass {
                spp: quantize(whole).clamp(self.min_spp, MAX_PASS_SPP),
                rows: self.height,
            }
        } else {
            Pass {
                spp: self.min_spp,
                rows: ((units / self.min_spp as f64) as u32).clamp(1, self.height),
            }
        }
    }
}

/// Rounds down to whole dispatches from [`DISPATCH_SPP`] on, to a power of two below it.
fn quantize(spp: f64) -> u32 {
    let s = spp.clamp(1.0, MAX_PASS_SPP as f64) as u32;
    if s >= DISPATCH_SPP {
        s / DISPATCH_SPP * DISPATCH_SPP
    } else {
        1 << (31 - s.leading_zeros())
    }
}

// Title line

/// What the title line shows.
#[derive(Clone, Debug, Default)]
pub struct Status {
    pub scene: String,
    pub spp: u64,
    pub seconds: f64,
    pub samples_per_second: f64,
    /// Estimated relative standard error, the RMS figure (∞ when unknown).
    pub relative_error: f64,
    /// 95th percentile over pixels of the per-pixel relative error (∞ when unknown; 0 in a
    /// `Status` built without it).
    pub p95_error: f64,
    pub estimator: String,
    pub sampler: String,
    pub pass_spp: u32,
    /// Rows per tile of a pass (the image's height when passes are not tiled).
    pub pass_rows: u32,
    pub fps: f64,
    pub paused: bool,
}

/// The window's title line.
pub fn title(s: &Status) -> String {
    let err = if s.relative_error.is_finite() {
        format!(
            "{:.2}% rms, p95 {:.2}%",
            100.0 * s.relative_error,
            100.0 * s.p95_error
        )
    } else {
        "–".to_string()
    };
    format!(
        "pathlab preview: {} | {} spp, {:.1} s, {:.3} M samples/s, rel. error {err} | {} {} | \
         pass {} spp × {} rows, {:.1} fps{}",
        s.scene,
        s.spp,
        s.seconds,
        s.samples_per_second / 1e6,
        s.estimator,
        s.sampler,
        s.pass_spp,
        s.pass_rows,
        s.fps,
        if s.paused { " | paused" } else { "" }
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene_camera() -> Camera {
        Camera::look_at(
            Vec3::new(0.0, 1.0, 4.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::Y,
            0.7,
        )
    }

    fn state() -> PreviewState {
        let cam = scene_camera();
        PreviewState {
            view: OrbitCamera::new(&cam, Vec3::new(0.0, 1.0, 0.0), 0.1),
            sampler: SamplerKind::Independent,
            estimator: Estimator::default(),
            width: 64,
            height: 48,
            fixed_size: false,
            minimized: false,
            exposure: 0.0,
            spp: None,
            lights: true,
            overlay: true,
        }
    }

    fn close(a: Vec3, b: Vec3) -> bool {
        (a - b).length() < 1e-4
    }

    #[test]
    fn unmoved_view_is_the_scene_camera_exactly() {
        let cam = scene_camera();
        let v = OrbitCamera::new(&cam, Vec3::new(0.0, 1.0, 0.0), 0.1);
        let c = v.camera();
        assert_eq!(c.position, cam.position);
        assert_eq!(c.forward, cam.forward);
        assert_eq!(c.up, cam.up);
        assert!((v.distance - 4.0).abs() < 1e-6);
        assert!(close(v.target, Vec3::new(0.0, 1.0, 0.0)));
    }

    #[test]
    fn orbit_keeps_the_target_and_distance() {
        let mut v = OrbitCamera::new(&scene_camera(), Vec3::new(0.0, 1.0, 0.0), 0.1);
        v.orbit(157.0, 0.0); // about a quarter turn
        let c = v.camera();
        assert!(((c.position - v.target).length() - 4.0).abs() < 1e-4);
        assert!(close(c.forward, (v.target - c.position).normalize()));
        // A quarter turn about +Y takes the eye from +Z to the ±X axis.
        assert!(c.position.z.abs() < 0.05, "{:?}", c.position);
        assert!((c.position.x.abs() - 4.0).abs() < 0.05);
        // Pitch is clamped short of the pole, and up stays orthogonal to forward.
        v.orbit(0.0, 1e6);
        let c = v.camera();
        assert!(v.pitch < std::f32::consts::FRAC_PI_2);
        assert!(c.forward.dot(c.up).abs() < 1e-4);
        assert!(c.position.y > 1.0 + 3.9);
    }

    #[test]
    fn pan_moves_target_and_eye_together_in_the_image_plane() {
        let mut v = OrbitCamera::new(&scene_camera(), Vec3::new(0.0, 1.0, 0.0), 0.1);
        let before = v.camera();
        // Dragging right by half the view height moves the scene right: the target moves left
        // by half the visible height at the target's distance.
        v.pan(24.0, 0.0, 48);
        let after = v.camera();
        let half_height = 4.0 * (0.35f32).tan();
        assert!(
            close(v.target, Vec3::new(-half_height, 1.0, 0.0)),
            "{:?}",
            v.target
        );
        assert!(close(after.forward, before.forward));
        assert!(close(
            after.position - before.position,
            v.target - Vec3::new(0.0, 1.0, 0.0)
        ));
        v.pan(0.0, 10.0, 48);
        assert!(v.target.y > 1.0);
    }

    #[test]
    fn zoom_scales_distance_and_stays_positive() {
        let mut v = OrbitCamera::new(&scene_camera(), Vec3::new(0.0, 1.0, 0.0), 0.1);
        v.zoom(1.0);
        assert!((v.distance - 3.6).abs() < 1e-5);
        v.zoom(-2.0);
        assert!((v.distance - 3.6 / 0.81).abs() < 1e-4);
        v.zoom(1e5);
        assert!(v.distance > 0.0 && v.camera().position.is_finite());
    }

    #[test]
    fn keys_map_to_actions() {
        assert_eq!(action_for_key("s"), Some(Action::NextSampler));
        assert_eq!(action_for_key("S"), Some(Action::NextSampler));
        assert_eq!(action_for_key("p"), Some(Action::Save));
        assert_eq!(action_for_key("r"), Some(Action::Reset));
        assert_eq!(action_for_key("Escape"), Some(Action::Quit));
        assert_eq!(action_for_key("="), Some(Action::ExposureUp));
        assert_eq!(action_for_key("H"), Some(Action::ToggleOverlay));
        assert_eq!(action_for_key("x"), None);
        assert_eq!(action_for_key(""), None);
        // Every key is listed once.
        for (i, (k, _, _)) in KEYS.iter().enumerate() {
            assert!(KEYS[i + 1..].iter().all(|(o, _, _)| o != k), "{k} twice");
        }
    }

    #[test]
    fn h_toggles_the_overlay_without_a_restart() {
        let mut s = state();
        assert!(s.overlay);
        assert_eq!(s.handle(Input::Key(Action::ToggleOverlay)), Effect::Redraw);
        assert!(!s.overlay);
        assert_eq!(s.handle(Input::Key(Action::ToggleOverlay)), Effect::Redraw);
        assert!(s.overlay);
    }

    #[test]
    fn camera_moves_and_reset_restart_the_accumulation() {
        let mut s = state();
        assert_eq!(s.handle(Input::Orbit { dx: 3.0, dy: 1.0 }), Effect::Restart);
        assert_eq!(s.handle(Input::Pan { dx: 3.0, dy: 1.0 }), Effect::Restart);
        assert_eq!(s.handle(Input::Zoom { steps: 1.0 }), Effect::Restart);
        assert_eq!(s.handle(Input::Key(Action::Reset)), Effect::Restart);
        assert_eq!(s.handle(Input::Key(Action::ResetView)), Effect::Restart);
        assert!(!s.view.moved());
        assert_eq!(s.view.camera().position, scene_camera().position);
        // Back at the scene camera already: nothing to restart.
        assert_eq!(s.handle(Input::Key(Action::ResetView)), Effect::Nothing);
        assert_eq!(s.handle(Input::Key(Action::Save)), Effect::Save);
        assert_eq!(s.handle(Input::Key(Action::Quit)), Effect::Quit);
    }

    #[test]
    fn sampler_integrator_and_strategy_keys_rebuild_with_valid_combinations() {
        let mut s = state();
        assert_eq!(s.handle(Input::Key(Action::NextSampler)), Effect::Rebuild);
        assert_eq!(s.sampler, SamplerKind::Stratified);
        // The path tracer has one strategy.
        assert_eq!(s.handle(Input::Key(Action::NextStrategy)), Effect::Nothing);
        let mut seen = Vec::new();
        for _ in 0..Integrator::ALL.len() {
            assert_eq!(
                s.handle(Input::Key(Action::NextIntegrator)),
                Effect::Rebuild
            );
            seen.push(s.estimator.integrator);
            assert!(validate(s.estimator.integrator, s.estimator.strategy).is_ok());
        }
        assert_eq!(seen.last(), Some(&Integrator::Path));
        s.handle(Input::Key(Action::NextIntegrator));
        assert_eq!(s.estimator.integrator, Integrator::Direct);
        for _ in 0..2 * Strategy::ALL.len() {
            assert_eq!(s.handle(Input::Key(Action::NextStrategy)), Effect::Rebuild);
            assert!(validate(s.estimator.integrator, s.estimator.strategy).is_ok());
            assert_ne!(s.estimator.strategy, Strategy::Cv);
        }
        // A scene without area lights keeps the path tracer.
        let mut dark = state();
        dark.lights = false;
        assert_eq!(
            dark.handle(Input::Key(Action::NextIntegrator)),
            Effect::Nothing
        );
        assert_eq!(dark.estimator.integrator, Integrator::Path);
    }

    #[test]
    fn resize_minimise_and_fixed_size() {
        let mut s = state();
        assert_eq!(
            s.handle(Input::Resize {
                width: 64,
                height: 48
            }),
            Effect::Redraw
        );
        assert_eq!(
            s.handle(Input::Resize {
                width: 100,
                height: 80
            }),
            Effect::Resize {
                width: 100,
                height: 80
            }
        );
        assert_eq!((s.width, s.height), (100, 80));
        // Minimised (a 0×0 size, or the window says so): sampling pauses, the size is kept.
        assert_eq!(
            s.handle(Input::Resize {
                width: 0,
                height: 0
            }),
            Effect::Nothing
        );
        assert!(s.minimized && !s.sampling(0));
        assert_eq!((s.width, s.height), (100, 80));
        assert_eq!(
            s.handle(Input::Resize {
                width: 100,
                height: 80
            }),
            Effect::Redraw
        );
        assert!(s.sampling(0));
        s.handle(Input::Minimized(true));
        assert!(!s.sampling(0));
        s.handle(Input::Minimized(false));
        // A fixed-size run keeps its accumulator whatever the window does.
        s.fixed_size = true;
        assert_eq!(
            s.handle(Input::Resize {
                width: 300,
                height: 200
            }),
            Effect::Redraw
        );
        assert_eq!((s.width, s.height), (100, 80));
    }

    #[test]
    fn sampling_stops_at_the_planned_count() {
        let mut s = state();
        assert!(s.sampling(1 << 20));
        s.spp = Some(16);
        assert!(s.sampling(15) && !s.sampling(16));
        s.spp = None;
        s.sampler = SamplerKind::Lhs;
        assert_eq!(s.planned_spp(), Some(INTERACTIVE_PLAN_SPP));
    }

    /// Runs `passes` passes, each costing `per_unit` seconds per sample per pixel per row.
    fn drive(p: &mut PassSizer, per_unit: f64, passes: usize) -> Vec<Pass> {
        (0..passes)
            .map(|_| {
                let pass = p.next();
                p.record(pass, pass.spp as f64 * pass.rows as f64 * per_unit);
                p.next()
            })
            .collect()
    }

    #[test]
    fn pass_size_converges_to_the_budget_in_whole_dispatches() {
        // 10 rows at 0.2 ms per row and sample: 2 ms per spp of the image. A 50 ms budget
        // wants 25 spp, 24 in whole dispatches.
        let mut p = PassSizer::new(0.05, 1, 10);
        assert_eq!(p.next(), Pass { spp: 1, rows: 8 });
        let spp: Vec<u32> = drive(&mut p, 0.0002, 8).iter().map(|q| q.spp).collect();
        // Work at most doubles per pass: all rows first, then powers of two below a dispatch.
        assert_eq!(&spp[..6], &[1, 2, 4, 8, 16, 24]);
        assert_eq!(p.next(), Pass { spp: 24, rows: 10 });
        // Very fast passes stop at the largest pass.
        drive(&mut p, 1e-9, 20);
        assert_eq!(
            p.next(),
            Pass {
                spp: MAX_PASS_SPP,
                rows: 10
            }
        );
        // Nonsense timings are ignored.
        p.record(Pass { spp: 8, rows: 10 }, f64::NAN);
        p.record(Pass { spp: 0, rows: 10 }, 1.0);
        assert_eq!(p.next().spp, MAX_PASS_SPP);
    }

    #[test]
    fn pass_size_tiles_rows_when_one_sample_per_pixel_is_over_budget() {
        // 100 rows at 10 ms per row and sample (1 s per spp of the image), 50 ms budget: 5 rows
        // of 1 spp per frame.
        let mut p = PassSizer::new(0.05, 1, 100);
        let passes = drive(&mut p, 0.01, 10);
        assert!(passes
            .iter()
            .all(|q| q.spp == 1 && q.rows >= 1 && q.rows <= 8));
        assert_eq!(p.next(), Pass { spp: 1, rows: 5 });
        // With whole dispatches required, a tile is 8 spp over fewer rows, at least one.
        let mut aligned = PassSizer::new(0.05, DISPATCH_SPP, 100);
        drive(&mut aligned, 0.01, 10);
        assert_eq!(aligned.next(), Pass { spp: 8, rows: 1 });
        // Slower still: never below one row.
        drive(&mut p, 10.0, 10);
        assert_eq!(p.next(), Pass { spp: 1, rows: 1 });
    }

    #[test]
    fn pass_size_follows_the_image_size() {
        let mut p = PassSizer::new(0.05, 1, 10);
        drive(&mut p, 0.0002, 10);
        assert_eq!(p.next(), Pass { spp: 24, rows: 10 });
        // Four times as wide, twice as high: 16 ms per spp of the image, 3 spp → 2.
        p.rescale(100, 400, 20);
        assert_eq!(p.next(), Pass { spp: 2, rows: 20 });
        // 40 times as wide again: 0.64 s per spp, 50 ms → 1 spp over 1.5 rows → 1 row.
        p.rescale(400, 16000, 20);
        assert_eq!(p.next(), Pass { spp: 1, rows: 1 });
        p.rescale(16000, 100, 10);
        assert_eq!(p.next(), Pass { spp: 24, rows: 10 });
    }

    #[test]
    fn title_shows_spp_time_rate_and_error() {
        let t = title(&Status {
            scene: "cornell-box".into(),
            spp: 128,
            seconds: 12.34,
            samples_per_second: 190_000.0,
            relative_error: 0.0123,
            p95_error: 0.0456,
            estimator: "path/mis-power".into(),
            sampler: "sobol".into(),
            pass_spp: 8,
            pass_rows: 30,
            fps: 9.5,
            paused: false,
        });
        for part in [
            "128 spp",
            "12.3 s",
            "0.190 M samples/s",
            "1.23% rms, p95 4.56%",
            "sobol",
            "pass 8 spp × 30 rows",
        ] {
            assert!(t.contains(part), "{t} lacks {part}");
        }
        let unknown = title(&Status {
            relative_error: f64::INFINITY,
            paused: true,
            ..Default::default()
        });
        assert!(unknown.contains("error –") && unknown.ends_with("paused"));
    }
}
