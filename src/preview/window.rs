//! The window shell: winit events in, [`Input`]s to the state machine, its [`Effect`]s carried
//! out on the renderer, one bounded pass and one displayed frame per turn of the event loop.

use super::control::{
    action_for_key, title, Effect, Input, OrbitCamera, Pass, PassSizer, PreviewState, Status,
};
use super::display::Display;
use super::overlay;
use super::PreviewArgs;
use crate::gpu::surface::SurfaceContext;
use crate::output::write_rgb8_png;
use crate::output::{self, ImageMeta};
use crate::render::interactive::Sweep;
use crate::render::{PreparedScene, RenderSettings, Renderer, DISPATCH_SPP};
use crate::scene::{Camera, Scene};
use anyhow::{anyhow, bail, Context as _, Result};
use std::sync::Arc;
use std::time::{Duration, Instant};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

/// How often the title line and the error estimate are refreshed.
const TITLE_EVERY: Duration = Duration::from_millis(250);
const ERROR_EVERY: Duration = Duration::from_secs(1);

/// Opens the preview window and runs until it is closed (or, with `--spp` and an output, until
/// the image is written).
pub fn run(args: PreviewArgs) -> Result<()> {
    if args.spp == Some(0) {
        bail!("--spp must be at least 1");
    }
    if !args.exposure.is_finite() {
        bail!("--exposure must be a finite number of stops");
    }
    if !(args.frame_ms.is_finite() && args.frame_ms > 0.0) {
        bail!("--frame-ms must be a positive number of milliseconds");
    }
    if args.screenshot.is_some() && args.spp.is_none() {
        bail!("--screenshot needs --spp: it is written when that many samples are done");
    }
    for p in args.save.iter().chain(&args.screenshot) {
        if output::OutputFormat::from_path(p)? != output::OutputFormat::Png {
            bail!(
                "{}: give a .png path (the .exr is written beside it)",
                p.display()
            );
        }
    }
    args.path.check()?;
    let estimator = args.technique.estimator()?;
    let scene = args.scene.load()?;
    let camera = scene.camera(args.scene.camera)?;
    let (width, height) = args.size.resolve(&camera);
    if width == 0 || height == 0 {
        bail!("image size {width}×{height}: both sides must be at least 1 pixel");
    }
    let bounds = scene.bounds();
    let lights = crate::scene::SceneFeatures::of(&scene).area_lights;
    let state = PreviewState {
        view: OrbitCamera::new(
            &camera,
            bounds.center(),
            0.05 * bounds.extent().max_element(),
        ),
        sampler: args.technique.sampler,
        estimator,
        width,
        height,
        fixed_size: args.spp.is_some(),
        minimized: false,
        exposure: args.exposure,
        spp: args.spp,
        lights,
        overlay: true,
    };
    let event_loop = EventLoop::new().map_err(|e| {
        anyhow!("cannot open a window ({e}): preview needs a display (set DISPLAY, or run it under xvfb-run)")
    })?;
    let mut app = App {
        args,
        name: scene.name.clone(),
        scene: Some(scene),
        prepared: None,
        initial: Some(state),
        live: None,
        error: None,
    };
    event_loop
        .run_app(&mut app)
        .map_err(|e| anyhow!("the window's event loop failed: {e}"))?;
    match app.error {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

struct App {
    args: PreviewArgs,
    /// The scene's name, and the scene until the window's GPU context exists to prepare it on.
    name: String,
    scene: Option<Scene>,
    prepared: Option<&'static PreparedScene<'static>>,
    /// The state until the window exists.
    initial: Option<PreviewState>,
    live: Option<Live>,
    error: Option<anyhow::Error>,
}

/// Measurements of a run, printed when it ends.
#[derive(Default)]
struct RunStats {
    frames: u64,
    /// Completed passes (sweeps over every row) and the tiles they ran as.
    passes: u64,
    tiles: u64,
    tile_seconds: f64,
    min_spp: u32,
    max_spp: u32,
    min_rows: u32,
    max_rows: u32,
}

/// Everything that exists once the window does.
struct Live {
    window: Arc<Window>,
    /// Leaked on purpose: the device lives as long as the process, and the renderer borrows it.
    gpu: &'static SurfaceContext<'static>,
    format: wgpu::TextureFormat,
    surface_size: (u32, u32),
    display: Display,
    renderer: Renderer<'static>,
    state: PreviewState,
    sizer: PassSizer,
    /// The pass in progress, when it runs as tiles of rows.
    sweep: Option<Sweep>,
    /// When the current accumulation started (restarts reset it).
    started: Instant,
    opened: Instant,
    last_title: Instant,
    last_minimized_check: Instant,
    last_error: Option<Instant>,
    relative_error: f64,
    p95_error: f64,
    frames_since_title: u64,
    fps: f64,
    cursor: Option<(f64, f64)>,
    left: bool,
    pan_button: bool,
    shift: bool,
    stats: RunStats,
}

impl Live {
    /// What the title line and the overlay show.
    fn status(&self, scene: &str) -> Status {
        let spp = self.renderer.samples_done();
        let seconds = self.started.elapsed().as_secs_f64();
        let (w, h) = self.renderer.size();
        Status {
            scene: scene.to_string(),
            spp,
            seconds,
            samples_per_second: spp as f64 * w as f64 * h as f64 / seconds.max(1e-9),
            relative_error: self.relative_error,
            p95_error: self.p95_error,
            estimator: self.state.estimator.name(),
            sampler: self.state.sampler.name().into(),
            pass_spp: self.sizer.next().spp,
            pass_rows: self.sizer.next().rows,
            fps: self.fps,
            paused: self.state.minimized,
        }
    }

    /// The error figures the title and overlay show, from `stats`.
    fn set_error(&mut self, stats: &crate::stats::PixelStats) {
        let e = stats.error_summary();
        self.relative_error = e.rms;
        self.p95_error = e.p95;
    }

    /// Refreshes the title line and the overlay's text.
    fn show_status(&mut self, scene: &str) {
        let status = self.status(scene);
        self.window.set_title(&title(&status));
        self.display.set_overlay(
            &self.gpu.gpu,
            overlay::lines(&status),
            overlay::scale_for(self.surface_size.0),
        );
    }

    /// The run's measurements, one line.
    fn summary(&self) -> String {
        let s = &self.stats;
        let wall = self.opened.elapsed().as_secs_f64();
        format!(
            "preview: {} spp at {}×{} in {} passes of {}..{} spp as {} tiles of {}..{} rows \
             (mean {:.1} ms per tile), {} frames in {:.2} s ({:.1} fps) on {}",
            self.renderer.samples_done(),
            self.state.width,
            self.state.height,
            s.passes,
            s.min_spp.min(s.max_spp),
            s.max_spp,
            s.tiles,
            s.min_rows.min(s.max_rows),
            s.max_rows,
            1000.0 * s.tile_seconds / s.tiles.max(1) as f64,
            s.frames,
            wall,
            s.frames as f64 / wall.max(1e-9),
            self.gpu.gpu.info.name
        )
    }
}

impl App {
    fn fail(&mut self, event_loop: &ActiveEventLoop, e: anyhow::Error) {
        if self.error.is_none() {
            self.error = Some(e);
        }
        event_loop.exit();
    }

    fn open(&mut self, event_loop: &ActiveEventLoop, state: PreviewState) -> Result<Live> {
        let attrs = Window::default_attributes()
            .with_title("pathlab preview")
            .with_inner_size(PhysicalSize::new(state.width, state.height));
        let window = Arc::new(
            event_loop
                .create_window(attrs)
                .context("cannot create the preview window")?,
        );
        let gpu: &'static SurfaceContext<'static> = Box::leak(Box::new(SurfaceContext::new(
            window.clone(),
            self.args.scene.adapter.as_deref(),
        )?));
        let format = gpu.format()?;
        let size = window.inner_size();
        let surface_size = (size.width.max(1), size.height.max(1));
        gpu.configure(format, surface_size.0, surface_size.1)?;
        if let Some(scene) = self.scene.take() {
            let prepared: &'static PreparedScene<'static> =
                Box::leak(Box::new(PreparedScene::new(&gpu.gpu, scene)?));
            self.prepared = Some(prepared);
        }
        let renderer = self.renderer(&gpu.gpu, &state)?;
        let mut display = Display::new(&gpu.gpu, format)?;
        display.bind(&gpu.gpu, &renderer);
        let min = if state.spp.is_some() { DISPATCH_SPP } else { 1 };
        let now = Instant::now();
        let mut live = Live {
            window,
            gpu,
            format,
            surface_size,
            display,
            renderer,
            sizer: PassSizer::new(self.args.frame_ms / 1000.0, min, state.height),
            sweep: None,
            state,
            started: now,
            opened: now,
            last_title: now,
            last_minimized_check: now,
            last_error: None,
            relative_error: f64::INFINITY,
            p95_error: f64::INFINITY,
            frames_since_title: 0,
            fps: 0.0,
            cursor: None,
            left: false,
            pan_button: false,
            shift: false,
            stats: RunStats {
                min_spp: u32::MAX,
                min_rows: u32::MAX,
                ..Default::default()
            },
        };
        live.show_status(&self.name);
        Ok(live)
    }

    /// A renderer for `state`: `render`'s settings from the same options.
    fn renderer(
        &self,
        ctx: &'static crate::gpu::GpuContext,
        state: &PreviewState,
    ) -> Result<Renderer<'static>> {
        let settings = RenderSettings {
            width: state.width,
            height: state.height,
            max_depth: self.args.path.max_depth,
            seed: self.args.path.seed,
            rr_depth: self.args.path.roulette(),
            pass_spp: None,
            count_rays: false,
            general_kernel: false,
            pacing: Default::default(),
            sampler: state.sampler,
        };
        let camera: Camera = state.view.camera();
        let prepared = self
            .prepared
            .filter(|p| std::ptr::eq(p.ctx, ctx))
            .ok_or_else(|| anyhow!("internal: the scene is not prepared on this GPU context"))?;
        Renderer::with_estimator(prepared, &camera, &settings, state.estimator)
    }

    /// Carries out what the state machine asked for.
    fn apply(&mut self, effect: Effect, before: &PreviewState, event_loop: &ActiveEventLoop) {
        let Some(live) = self.live.as_mut() else {
            return;
        };
        let result: Result<()> = match effect {
            Effect::Nothing => Ok(()),
            Effect::Redraw => {
                live.window.request_redraw();
                Ok(())
            }
            Effect::Restart => {
                live.sweep = None;
                live.started = Instant::now();
                live.relative_error = f64::INFINITY;
                live.p95_error = f64::INFINITY;
                live.renderer.set_camera(&live.state.view.camera())
            }
            Effect::Rebuild | Effect::Resize { .. } => {
                let state = live.state.clone();
                let gpu = live.gpu;
                let old_width = live.renderer.size().0;
                match self.renderer(&gpu.gpu, &state) {
                    Ok(r) => {
                        let live = self.live.as_mut().expect("the window is open");
                        live.renderer = r;
                        live.sweep = None;
                        live.display.bind(&gpu.gpu, &live.renderer);
                        live.sizer.rescale(old_width, state.width, state.height);
                        live.started = Instant::now();
                        live.relative_error = f64::INFINITY;
                        live.p95_error = f64::INFINITY;
                        Ok(())
                    }
                    Err(e) => {
                        // A combination the scene cannot run: say so and keep the last one.
                        eprintln!("preview: {e:#}");
                        let live = self.live.as_mut().expect("the window is open");
                        live.state.sampler = before.sampler;
                        live.state.estimator = before.estimator;
                        live.state.width = before.width;
                        live.state.height = before.height;
                        Ok(())
                    }
                }
            }
            Effect::Save => self.save().map(|paths| {
                for p in paths {
                    eprintln!("wrote {}", p.display());
                }
            }),
            Effect::Quit => {
                event_loop.exit();
                Ok(())
            }
        };
        if let Err(e) = result {
            self.fail(event_loop, e);
        }
    }

    /// Writes the current image as `render` does (PNG and EXR); returns the paths.
    fn save(&mut self) -> Result<Vec<std::path::PathBuf>> {
        let live = self.live.as_mut().context("no image yet")?;
        // A pass half done over the rows would save rows with different sample counts.
        if let Some(mut sweep) = live.sweep.take() {
            while !live.renderer.run_tile(&mut sweep, u32::MAX)? {}
        }
        let live = self.live.as_ref().context("no image yet")?;
        let sums = live.renderer.peek_sums()?;
        let stats = sums.stats();
        let meta = ImageMeta {
            spp: sums.n,
            seconds: live.started.elapsed().as_secs_f64(),
            seed: self.args.path.seed as u64,
            adapter: live.gpu.gpu.info.name.clone(),
            scene: self.name.clone(),
            extra: vec![
                ("max_depth".into(), self.args.path.max_depth.to_string()),
                ("integrator".into(), live.state.estimator.name()),
                ("sampler".into(), live.state.sampler.name().into()),
            ],
        };
        let paths = self.args.save_paths(&self.name).to_vec();
        output::write_outputs(
            &paths,
            &stats,
            &meta,
            live.state.exposure,
            self.args.tonemap,
        )
        .context("saving the preview image failed")?;
        Ok(paths)
    }

    /// A `--spp` run is done: write what was asked for, report and close.
    fn finish(&mut self, event_loop: &ActiveEventLoop) -> Result<()> {
        if self.args.save.is_some() {
            for p in self.save()? {
                eprintln!("wrote {}", p.display());
            }
        }
        let live = self.live.as_mut().context("no window")?;
        if let Some(path) = &self.args.screenshot {
            let (w, h) = live.surface_size;
            // The overlay as of the last sample.
            live.set_error(&live.renderer.peek_sums()?.stats());
            live.show_status(&self.name);
            live.display.update(
                &live.gpu.gpu,
                &live.renderer,
                (w, h),
                (live.state.exposure, self.args.tonemap),
                None,
                live.state.overlay,
            );
            let rgb = live.display.capture(&live.gpu.gpu, w, h)?;
            write_rgb8_png(path, w, h, &rgb)?;
            let (ow, oh) = live.display.overlay_size();
            if live.state.overlay {
                eprintln!(
                    "wrote {} (overlay {}×{} at the top left)",
                    path.display(),
                    ow.min(w),
                    oh.min(h)
                );
            } else {
                eprintln!("wrote {}", path.display());
            }
        }
        event_loop.exit();
        Ok(())
    }

    /// One bounded piece of sampling (a tile of a pass), when sampling runs.
    fn sample(&mut self) -> Result<bool> {
        let live = self.live.as_mut().context("no window")?;
        if live.state.minimized {
            return Ok(false);
        }
        let planned = live.state.planned_spp();
        let mut sweep = match live.sweep.take() {
            Some(s) => s,
            None => {
                if !live.state.sampling(live.renderer.samples_done()) {
                    return Ok(false);
                }
                match live.renderer.begin_sweep(live.sizer.next().spp, planned) {
                    Some(s) => s,
                    None => return Ok(false),
                }
            }
        };
        let first = sweep.next_row;
        let t = Instant::now();
        let done = live.renderer.run_tile(&mut sweep, live.sizer.next().rows)?;
        let seconds = t.elapsed().as_secs_f64();
        let rows = sweep.next_row - first;
        live.sizer.record(
            Pass {
                spp: sweep.spp,
                rows,
            },
            seconds,
        );
        let s = &mut live.stats;
        s.tiles += 1;
        s.tile_seconds += seconds;
        s.min_rows = s.min_rows.min(rows);
        s.max_rows = s.max_rows.max(rows);
        if done {
            s.passes += 1;
            s.min_spp = s.min_spp.min(sweep.spp);
            s.max_spp = s.max_spp.max(sweep.spp);
        } else {
            live.sweep = Some(sweep);
        }
        Ok(true)
    }

    /// Draws the running mean into the window and refreshes the title line.
    fn draw(&mut self) -> Result<()> {
        let tonemap = self.args.tonemap;
        let live = self.live.as_mut().context("no window")?;
        let gpu = live.gpu;
        let frame = match gpu.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(f)
            | wgpu::CurrentSurfaceTexture::Suboptimal(f) => f,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                let (w, h) = live.surface_size;
                return gpu.configure(live.format, w, h);
            }
            wgpu::CurrentSurfaceTexture::Timeout
            | wgpu::CurrentSurfaceTexture::Occluded
            | wgpu::CurrentSurfaceTexture::Validation => return Ok(()),
        };
        live.display.update(
            &gpu.gpu,
            &live.renderer,
            live.surface_size,
            (live.state.exposure, tonemap),
            live.sweep,
            live.state.overlay,
        );
        let view = frame.texture.create_view(&Default::default());
        let mut enc = gpu
            .gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("preview frame"),
            });
        live.display.draw(&mut enc, &view);
        gpu.gpu.queue.submit([enc.finish()]);
        gpu.gpu.queue.present(frame);
        gpu.gpu.check()?;
        live.stats.frames += 1;
        live.frames_since_title += 1;

        let now = Instant::now();
        // Between passes only: mid-pass, rows hold different sample counts.
        if live.sweep.is_none() && live.last_error.is_none_or(|t| now - t >= ERROR_EVERY) {
            live.set_error(&live.renderer.peek_sums()?.stats());
            live.last_error = Some(now);
        }
        let since = now - live.last_title;
        if since >= TITLE_EVERY {
            live.fps = live.frames_since_title as f64 / since.as_secs_f64();
            live.frames_since_title = 0;
            live.last_title = now;
            live.show_status(&self.name);
        }
        Ok(())
    }

    fn input(&mut self, input: Input, event_loop: &ActiveEventLoop) {
        let Some(live) = self.live.as_mut() else {
            return;
        };
        let before = live.state.clone();
        let effect = live.state.handle(input);
        self.apply(effect, &before, event_loop);
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        let Some(state) = self.initial.take() else {
            return;
        };
        match self.open(event_loop, state) {
            Ok(live) => {
                live.window.request_redraw();
                self.live = Some(live);
            }
            Err(e) => self.fail(event_loop, e),
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        if self.live.is_none() {
            return;
        }
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                if let Some(live) = self.live.as_mut() {
                    if size.width > 0 && size.height > 0 {
                        live.surface_size = (size.width, size.height);
                        if let Err(e) = live.gpu.configure(live.format, size.width, size.height) {
                            return self.fail(event_loop, e);
                        }
                    }
                }
                self.input(
                    Input::Resize {
                        width: size.width,
                        height: size.height,
                    },
                    event_loop,
                );
            }
            WindowEvent::Occluded(hidden) => self.input(Input::Minimized(hidden), event_loop),
            WindowEvent::ModifiersChanged(m) => {
                if let Some(live) = self.live.as_mut() {
                    live.shift = m.state().shift_key();
                }
            }
            // Presses only: not key repeat, nor the keys X11 reports held when focus arrives.
            WindowEvent::KeyboardInput {
                event,
                is_synthetic: false,
                ..
            } if event.state == ElementState::Pressed && !event.repeat => {
                let action = match &event.logical_key {
                    Key::Named(NamedKey::Escape) => action_for_key("Escape"),
                    Key::Character(s) => action_for_key(s.as_str()),
                    _ => None,
                };
                if let Some(a) = action {
                    self.input(Input::Key(a), event_loop);
                }
            }
            WindowEvent::MouseInput { state, button, .. } => {
                if let Some(live) = self.live.as_mut() {
                    let down = state == ElementState::Pressed;
                    match button {
                        MouseButton::Left => live.left = down,
                        MouseButton::Right | MouseButton::Middle => live.pan_button = down,
                        _ => {}
                    }
                }
            }
            WindowEvent::CursorMoved { position, .. } => {
                let Some(live) = self.live.as_mut() else {
                    return;
                };
                let last = live.cursor.replace((position.x, position.y));
                let Some((x0, y0)) = last else {
                    return;
                };
                let (dx, dy) = ((position.x - x0) as f32, (position.y - y0) as f32);
                if dx == 0.0 && dy == 0.0 {
                    return;
                }
                let input = if live.pan_button || (live.left && live.shift) {
                    Input::Pan { dx, dy }
                } else if live.left {
                    Input::Orbit { dx, dy }
                } else {
                    return;
                };
                self.input(input, event_loop);
            }
            WindowEvent::MouseWheel { delta, .. } => {
                let steps = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => (p.y / 50.0) as f32,
                };
                if steps != 0.0 {
                    self.input(Input::Zoom { steps }, event_loop);
                }
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.draw() {
                    self.fail(event_loop, e);
                }
            }
            _ => {}
        }
    }

    fn exiting(&mut self, _event_loop: &ActiveEventLoop) {
        if let Some(live) = &self.live {
            eprintln!("{}", live.summary());
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        if self.live.is_none() || event_loop.exiting() {
            return;
        }
        // Minimising: X11 and others say so only when asked (no 0×0 resize, no occlusion event).
        let now = Instant::now();
        let minimized = self.live.as_mut().and_then(|live| {
            if now - live.last_minimized_check < TITLE_EVERY {
                return None;
            }
            live.last_minimized_check = now;
            live.window
                .is_minimized()
                .filter(|&m| m != live.state.minimized)
        });
        if let Some(m) = minimized {
            self.input(Input::Minimized(m), event_loop);
        }
        let sampled = match self.sample() {
            Ok(s) => s,
            Err(e) => return self.fail(event_loop, e),
        };
        let live = self.live.as_ref().expect("the window is open");
        let finished = !sampled
            && live
                .state
                .spp
                .is_some_and(|n| live.renderer.samples_done() >= n);
        if finished && (self.args.save.is_some() || self.args.screenshot.is_some()) {
            if let Err(e) = self.finish(event_loop) {
                self.fail(event_loop, e);
            }
            return;
        }
        // Keep turning (and showing new samples) while sampling; otherwise sleep until an event.
        if sampled {
            live.window.request_redraw();
        }
        event_loop.set_control_flow(if sampled {
            ControlFlow::Poll
        } else if live.state.minimized {
            ControlFlow::WaitUntil(now + TITLE_EVERY)
        } else {
            ControlFlow::Wait
        });
    }
}
