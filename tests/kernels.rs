//! Every kernel variant the host can compose is valid (naga, no GPU), and the composition leaves
//! out what a scene does not need.

use pathlab::bsdf::BsdfKind;
use pathlab::integrator::Estimator;
use pathlab::render::kernel::{kernel, EnvFeature, KernelFeatures, KernelOptions};
use pathlab::sampler::SamplerKind;
use pathlab::texture::attributes::TriAttributeLayout;

fn compose(f: &KernelFeatures, e: &Estimator, o: &KernelOptions) -> pathlab::shader::Kernel {
    let k = kernel(f, e, o).unwrap_or_else(|e| panic!("{}: {e:#}", f.name()));
    if let Err(e) = k.validate() {
        panic!("{e:#}");
    }
    k
}

#[test]
fn every_path_kernel_variant_validates() {
    for area_lights in [false, true] {
        for &sampler in SamplerKind::ALL {
            for brute_force in [None, Some(1), Some(32), Some(64)] {
                for pixel_major in [false, true] {
                    for (env, punctual) in [
                        (EnvFeature::None, false),
                        (EnvFeature::Constant, true),
                        (EnvFeature::Map, false),
                        (EnvFeature::Map, true),
                    ] {
                        // Both BSDFs, each with every light combination.
                        let bsdf = BsdfKind::ALL[(brute_force.unwrap_or(0) as usize / 32) % 2];
                        // Textures with every optional attribute and alpha in one
                        // combination, vertex colours alone in another.
                        let all_surface = env == EnvFeature::Map && punctual;
                        let attributes = if all_surface {
                            Some(TriAttributeLayout {
                                uv1: true,
                                color: true,
                                tangent: true,
                            })
                        } else if env == EnvFeature::Constant {
                            Some(TriAttributeLayout {
                                color: true,
                                ..Default::default()
                            })
                        } else {
                            None
                        };
                        let f = KernelFeatures {
                            area_lights,
                            sampler,
                            brute_force,
                            env,
                            punctual,
                            bsdf,
                            textures: all_surface,
                            attributes,
                            alpha: all_surface || env == EnvFeature::Constant,
                        };
                        let o = KernelOptions {
                            count_rays: brute_force == Some(32),
                            nan_every: if pixel_major { 4 } else { 0 },
                            pixel_major,
                            // The per-pixel plan of adaptive sampling (not with pixel-major).
                            adaptive: !pixel_major && area_lights,
                            refill: false,
                            // Both ways of reading the BVH's records.
                            int64: sampler == SamplerKind::Sobol,
                            private_materials: if area_lights { 3 } else { 0 },
                            // The lights from constants (used by brute force on constants).
                            const_lights: if pixel_major { 0 } else { 2 },
                            // Large triangles tested ahead of the BVH (bvh::hoist; the brute
                            // force ignores it).
                            hoisted: if !f.alpha && sampler == SamplerKind::Sobol {
                                3
                            } else {
                                0
                            },
                        };
                        compose(&f, &Estimator::default(), &o);
                        // The refill layout (whole dispatches only), with and without the plan.
                        if !pixel_major {
                            let refill = KernelOptions { refill: true, ..o };
                            compose(&f, &Estimator::default(), &refill);
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn environment_code_is_left_out_where_the_scene_has_none() {
    let with = |env| {
        compose(
            &KernelFeatures {
                env,
                ..KernelFeatures::ALL
            },
            &Estimator::default(),
            &KernelOptions::default(),
        )
    };
    let none = with(EnvFeature::None);
    assert!(!none.has_function("env_radiance") && !none.has_global("env_texels"));
    let constant = with(EnvFeature::Constant);
    assert!(constant.has_function("env_radiance") && !constant.has_global("env_texels"));
    assert!(!constant.has_function("env_sample"));
    let map = with(EnvFeature::Map);
    assert!(map.has_global("env_texels") && map.has_function("env_sample"));
    // The map's texel table is binding 5 of group 0, and only its kernels use it.
    assert!(map.used_bindings("render").unwrap().contains(&(0, 5)));
    assert!(!constant.used_bindings("render").unwrap().contains(&(0, 5)));
    // Punctual lights: their code and their table (binding 6) only where the scene has them.
    assert!(!map.has_function("direct_punctual") && !map.has_global("punctual_lights"));
    let punctual = compose(
        &KernelFeatures {
            punctual: true,
            ..KernelFeatures::ALL
        },
        &Estimator::default(),
        &KernelOptions::default(),
    );
    assert!(punctual.has_function("direct_punctual"));
    assert!(punctual.used_bindings("render").unwrap().contains(&(0, 6)));
    assert!(!punctual.has_global("env_texels"));
}

#[test]
fn hoisted_tests_are_compiled_in_only_for_a_split_scene() {
    // KernelOptions::hoisted (bvh::hoist): the straight-line tests ahead of the BVH, only where
    // the scene's BVH leaves its largest triangles out; refused with cut-out materials, whose
    // scenes hoist nothing.
    let e = Estimator::default();
    let with = |hoisted, alpha| {
        pathlab::render::kernel::composition(
            &KernelFeatures {
                alpha,
                ..KernelFeatures::ALL
            },
            &e,
            &KernelOptions {
                hoisted,
                ..KernelOptions::default()
            },
        )
    };
    let plain = with(0, false).unwrap().compose().unwrap();
    let split = with(5, false).unwrap().compose().unwrap();
    assert!(!plain.has_function("brute_hoisted"));
    assert!(split.has_function("brute_hoisted"));
    let err = with(5, true).expect_err("hoisting with cut-out materials");
    assert!(err.contains("cut-out"), "{err}");
    // The brute force tests every triangle itself: the option changes nothing there.
    let brute = KernelFeatures {
        brute_force: Some(32),
        ..KernelFeatures::ALL
    };
    let o = KernelOptions {
        hoisted: 5,
        ..KernelOptions::default()
    };
    assert!(!compose(&brute, &e, &o).has_function("brute_hoisted"));
}

#[test]
fn light_sampling_code_is_left_out_without_area_lights() {
    let e = Estimator::default();
    let o = KernelOptions::default();
    let with = compose(&KernelFeatures::ALL, &e, &o);
    let without = compose(
        &KernelFeatures {
            area_lights: false,
            ..KernelFeatures::ALL
        },
        &e,
        &o,
    );
    assert!(with.has_global("lights") && with.has_function("pick_light"));
    assert!(!without.has_global("lights"));
    assert!(!without.has_function("pick_light"));
    assert!(without.wgsl().unwrap().len() < with.wgsl().unwrap().len());
}

#[test]
fn options_are_compiled_in_only_when_asked_for() {
    let e = Estimator::default();
    let f = KernelFeatures::ALL;
    let plain = compose(&f, &e, &KernelOptions::default()).wgsl().unwrap();
    let counting = compose(
        &f,
        &e,
        &KernelOptions {
            count_rays: true,
            ..Default::default()
        },
    )
    .wgsl()
    .unwrap();
    assert!(!plain.contains("atomicAdd(&counters") || plain.matches("atomicAdd").count() == 1);
    assert!(counting.matches("atomicAdd").count() > plain.matches("atomicAdd").count());
    // The brute-force kernel of a small scene (at most 64 triangles) binds no BVH and walks no
    // tree, and binds no triangles either (they are constants).
    for n in [12, 64] {
        let brute = compose(
            &KernelFeatures {
                brute_force: Some(n),
                ..f
            },
            &e,
            &KernelOptions::default(),
        );
        let used = brute.used_bindings("render").unwrap();
        assert!(
            !used.contains(&(0, 0)) && !used.contains(&(0, 1)),
            "{n} triangles"
        );
        assert!(!brute.has_global("bvh_nodes"));
        assert!(!brute.has_function("bvh_traverse"));
    }
    // No uniform buffer steers a kernel's control flow: lavapipe would inline its values and make
    // a new shader variant whenever they change (the parameters change at every dispatch; they
    // are a storage buffer).
    for n in [None, Some(32)] {
        let k = compose(
            &KernelFeatures {
                brute_force: n,
                ..f
            },
            &e,
            &KernelOptions::default(),
        );
        assert!(!k.wgsl().unwrap().contains("var<uniform>"), "{n:?}");
    }
    // The straight-line brute force reads the hit's shading record from its constants, and with
    // `const_lights` every kernel reads the lights' records from them too: then the path kernel
    // binds no light table (binding 4), and the straight-line one no shading records (binding 2)
    // either; with the BVH a hit still reads its shading record.
    for (n, const_lights, lights, shading) in [
        (Some(32), 0, true, true),
        (Some(32), 2, false, false),
        (None, 2, false, true),
        (None, 0, true, true),
    ] {
        let k = compose(
            &KernelFeatures {
                brute_force: n,
                ..f
            },
            &e,
            &KernelOptions {
                const_lights,
                ..Default::default()
            },
        );
        let used = k.used_bindings("render").unwrap();
        let what = format!("{n:?} triangles, const_lights {const_lights}");
        assert_eq!(used.contains(&(0, 4)), lights, "{what}");
        assert_eq!(used.contains(&(0, 2)), shading, "{what}");
    }
}

/// The refill layout (8 paths per invocation) is chosen only where 8 paths' loop iterations stay
/// within half of llvmpipe's bound, and is refused for integrators without path segments.
#[test]
fn refill_is_kept_within_the_loop_bound() {
    use pathlab::render::kernel::refill_fits;
    let with = |brute_force, alpha| KernelFeatures {
        brute_force,
        alpha,
        ..KernelFeatures::ALL
    };
    // Straight-line brute force: the path loop alone (the stress suite's depth-256 furnace
    // fits one path per invocation, not eight).
    assert!(refill_fits(&with(Some(36), false), 8));
    // The largest depths README "Conventions and limits" states: 62 here, 10 with the BVH.
    assert!(refill_fits(&with(Some(36), false), 62));
    assert!(!refill_fits(&with(Some(36), false), 63));
    assert!(!refill_fits(&with(Some(36), false), 256));
    // The BVH at the default depth, not at a deep one; never with cut-out layers.
    assert!(refill_fits(&with(None, false), 8));
    assert!(refill_fits(&with(None, false), 10));
    assert!(!refill_fits(&with(None, false), 11));
    assert!(!refill_fits(&with(Some(36), true), 8));
    let without: Vec<Estimator> = Estimator::all()
        .into_iter()
        .filter(|e| !e.integrator.info().segments)
        .collect();
    assert!(!without.is_empty());
    for e in without {
        let o = KernelOptions {
            refill: true,
            ..Default::default()
        };
        let Err(err) = kernel(&with(Some(36), false), &e, &o) else {
            panic!("{}: the refill layout was accepted", e.name());
        };
        assert!(format!("{err:#}").contains("refill"), "{err:#}");
    }
    let pixel_major = KernelOptions {
        refill: true,
        pixel_major: true,
        ..Default::default()
    };
    assert!(kernel(&with(Some(36), false), &Estimator::default(), &pixel_major).is_err());
}

/// The kernels read the parameters from `params`, a private copy that each entry point must make
/// of the storage buffer `params_buffer` before anything else (shaders/render/common.wgsl); an entry
/// point that forgot would read zeros. Every entry point of a shader that imports `params`
/// starts with the copy.
#[test]
fn every_entry_point_that_reads_the_parameters_copies_them_first() {
    let mut checked = 0;
    for (path, src) in pathlab::shader::files() {
        if !src.contains("@compute") || !src.contains("common::{params") {
            continue;
        }
        for entry in src.split("@compute").skip(1) {
            let body = &entry[entry.find(") {").expect("an entry point's body") + 3..];
            let first = body.lines().map(str::trim).find(|l| !l.is_empty());
            assert_eq!(
                first,
                Some("params = params_buffer;"),
                "shaders/{path}: an entry point does not start by copying the parameters"
            );
            checked += 1;
        }
    }
    assert!(checked >= 2, "only {checked} entry points found");
}

/// The private copy of the materials is compiled only into refill kernels that ask for it
/// (KernelOptions::private_materials), and then every material read goes through it: the
/// storage buffer is read only by the copy loop.
#[test]
fn private_materials_only_where_asked_for() {
    let f = KernelFeatures::ALL;
    let e = Estimator::default();
    let with = |refill: bool, n: u32| {
        compose(
            &f,
            &e,
            &KernelOptions {
                refill,
                private_materials: n,
                ..KernelOptions::default()
            },
        )
    };
    assert!(with(true, 4).has_global("materials_copy"));
    assert!(!with(true, 0).has_global("materials_copy"));
    assert!(!with(false, 4).has_global("materials_copy"));
    let src = pathlab::shader::files()
        .filter(|(p, _)| *p != "render/scene.wgsl")
        .map(|(p, s)| (p, s.contains("materials[")))
        .find(|(_, direct)| *direct);
    assert_eq!(src, None, "a shader reads the material buffer directly");
}
