//! A device lost during a render (here `Device::destroy`, as a driver reset would end it): the
//! render returns an error instead of hanging or panicking, what was folded into the host's
//! totals before survives, and `render`'s salvage writes it with an error that says so. This
//! file makes its own device (it destroys it), not the shared one of `common`.

mod common;

use pathlab::gpu::GpuContext;
use pathlab::integrator::Estimator;
use pathlab::output::ImageMeta;
use pathlab::render::{PreparedScene, Renderer, Stop};
use pathlab::scene::builtin::cornell_box;

#[test]
fn a_lost_device_ends_the_render_with_an_error_and_keeps_what_was_folded() {
    let ctx = GpuContext::new(None).expect("a Vulkan adapter (lavapipe in CI)");
    let prepared = PreparedScene::new(&ctx, cornell_box()).unwrap();
    let camera = prepared.scene.camera(None).unwrap();
    let settings = common::settings(32, 3, 1);
    let mut r =
        Renderer::with_estimator(&prepared, &camera, &settings, Estimator::default()).unwrap();
    r.render_spp(16).unwrap();
    // Fold the first 16 samples per pixel into the host's totals.
    let folded = r.sums().unwrap();
    assert_eq!(folded.n, 16);

    let stop = Stop {
        spp: Some(4096),
        time: None,
    };
    let t = std::time::Instant::now();
    let mut passes = 0;
    let result = r.render(stop, |_| {
        passes += 1;
        if passes == 1 {
            ctx.device.destroy();
        }
    });
    let err = result.expect_err("a render on a destroyed device must fail");
    let msg = format!("{err:#}");
    assert!(
        msg.contains("lost") || msg.contains("destroyed") || msg.contains("invalid"),
        "the error must say the device is gone: {msg}"
    );
    // It failed at the next pass, not after the 4096 samples it was asked for.
    assert!(passes <= 2, "{passes} passes ran on a destroyed device");
    assert!(
        t.elapsed().as_secs() < 120,
        "the failure took {:?}",
        t.elapsed()
    );
    assert_eq!(r.folded().n, 16);
    assert_eq!(
        r.folded().sum,
        folded.sum,
        "the folded totals are kept as they were"
    );

    // `pathlab render`'s salvage writes them, and the error names the files.
    let dir = common::temp_dir("device-lost");
    let paths = vec![dir.join("partial.exr"), dir.join("partial.png")];
    let meta = ImageMeta {
        scene: "cornell-box".into(),
        ..Default::default()
    };
    let err = pathlab::render::cli::salvage(&r, err, &paths, &meta, (0.0, Default::default()));
    let msg = format!("{err:#}");
    assert!(msg.contains("partial.exr") && msg.contains("16"), "{msg}");
    let exr = pathlab::output::read_exr(&paths[0]).unwrap();
    let want = folded.stats();
    assert_eq!(exr.width, 32);
    assert_eq!(
        exr.mean, want.mean,
        "the EXR holds the folded samples' mean"
    );
    assert!(paths[1].exists());
}
