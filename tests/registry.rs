//! The technique registries and the WGSL composer: every registered technique has its WGSL module
//! implementing its family's interface, names round-trip, the command line offers exactly the
//! registered techniques with their help lines, and composed kernels read like their sources.

use clap::ValueEnum;
use pathlab::bsdf::BsdfKind;
use pathlab::integrator::{Estimator, Integrator, Strategy};
use pathlab::render::kernel::{kernel, KernelFeatures, KernelOptions};
use pathlab::sampler::SamplerKind;
use pathlab::shader::{self, Composition};

/// A family: its interface's import path, (name, WGSL file) per technique, the functions every
/// implementation defines.
type Family = (
    &'static str,
    Vec<(&'static str, &'static str)>,
    &'static [&'static str],
);

/// Every technique's module exists, declares its family's interface path and defines the
/// interface's entry functions; no two techniques of a family share a module.
#[test]
fn every_technique_module_implements_its_interface() {
    let families: Vec<Family> = vec![
        (
            "pathlab::sampler",
            SamplerKind::ALL
                .iter()
                .map(|k| (k.name(), k.info().wgsl))
                .collect(),
            &[
                "fn sampler_start(",
                "fn sampler_next_1d(",
                "fn sampler_next_2d(",
            ],
        ),
        (
            "pathlab::integrator",
            Integrator::ALL
                .iter()
                .map(|k| (k.name(), k.info().wgsl))
                .collect(),
            &["fn estimate("],
        ),
        (
            "pathlab::strategy",
            Strategy::ALL
                .iter()
                .map(|k| (k.name(), k.info().wgsl))
                .collect(),
            &["fn incident("],
        ),
        (
            "pathlab::bsdf",
            BsdfKind::ALL
                .iter()
                .map(|k| (k.name(), k.info().wgsl))
                .collect(),
            &["fn bsdf_eval(", "fn bsdf_pdf(", "fn bsdf_sample("],
        ),
    ];
    for (interface, members, functions) in families {
        let mut files: Vec<&str> = members.iter().map(|(_, f)| *f).collect();
        files.sort_unstable();
        files.dedup();
        assert_eq!(
            files.len(),
            members.len(),
            "{interface}: two techniques share a file"
        );
        for (name, file) in members {
            let src = shader::source(file).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert!(
                src.contains(&format!("#define_import_path {interface}\n")),
                "{file} must implement {interface}"
            );
            for f in functions {
                assert!(src.contains(f), "{file} lacks `{f}`");
            }
            // The mirrored Rust file exists beside it (src/<family>/<name>.rs).
            let rust = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("src")
                .join(file.replace(".wgsl", ".rs"));
            assert!(
                rust.exists(),
                "{file} has no Rust file at {}",
                rust.display()
            );
        }
        // The interface is exactly the registered files: no stray implementation.
        let (_, implementers) = shader::interfaces()
            .into_iter()
            .find(|(n, _)| n == interface)
            .unwrap_or_else(|| panic!("{interface} is not an interface"));
        let mut implementers = implementers;
        implementers.sort_unstable();
        assert_eq!(
            implementers, files,
            "{interface}: files outside the registry implement it"
        );
    }
}

/// The command line's possible values are the registry's names, in its order, each with its
/// descriptor's help line; names parse back and unknown names list the family.
#[test]
fn command_line_values_come_from_the_registries() {
    fn check<
        T: ValueEnum + std::str::FromStr<Err = String> + PartialEq + std::fmt::Debug + Copy,
    >(
        all: &[T],
        name: impl Fn(T) -> &'static str,
        help: impl Fn(T) -> &'static str,
    ) {
        let values: Vec<(String, String)> = T::value_variants()
            .iter()
            .map(|v| {
                let p = v.to_possible_value().unwrap();
                (p.get_name().to_string(), p.get_help().unwrap().to_string())
            })
            .collect();
        let want: Vec<(String, String)> = all
            .iter()
            .map(|&t| (name(t).to_string(), help(t).to_string()))
            .collect();
        assert_eq!(values, want);
        for &t in all {
            assert_eq!(name(t).parse::<T>(), Ok(t));
        }
        let e = "no-such-technique".parse::<T>().unwrap_err();
        assert!(e.contains(name(all[0])), "{e}");
    }
    check(SamplerKind::ALL, |k| k.name(), |k| k.info().help);
    check(Integrator::ALL, |k| k.name(), |k| k.info().help);
    check(Strategy::ALL, |k| k.name(), |k| k.info().help);
    check(BsdfKind::ALL, |k| k.name(), |k| k.info().help);
    assert_eq!(SamplerKind::default(), SamplerKind::Independent);
    assert_eq!(Estimator::default().name(), "path/mis-power");
}

/// Composed kernels keep their sources' names (the composer's module decorations are dropped
/// where the name stays unique), so messages and dumps read as the WGSL files do.
#[test]
fn composed_kernels_read_like_their_sources() {
    let k = kernel(
        &KernelFeatures::ALL,
        &Estimator::default(),
        &KernelOptions::default(),
    )
    .unwrap();
    let wgsl = k.wgsl().unwrap();
    for name in [
        "fn estimate(",
        "fn sampler_start(",
        "fn trace_closest(",
        "struct Params",
        "var<storage> params",
    ] {
        assert!(wgsl.contains(name), "the composed kernel lacks `{name}`");
    }
    assert!(
        !wgsl.contains("naga_oil"),
        "decorated names left in the composed kernel"
    );
}

/// The composer refuses what it cannot compose, naming the module: an import no file defines,
/// an interface left unbound, and a binding to a file that does not exist.
#[test]
fn composition_errors_name_what_is_wrong() {
    let err = |c: Composition| c.compose().err().expect("must fail").to_string();
    let e = err(Composition::inline(
        "missing import",
        "#import pathlab::nothing::here\n@compute @workgroup_size(1) fn main() { here(); }",
    ));
    assert!(
        e.contains("pathlab::nothing") && e.contains("missing import"),
        "{e}"
    );
    let e = err(Composition::new("render/entry.wgsl"));
    assert!(
        e.contains("interface") && e.contains("must bind one"),
        "{e}"
    );
    let e =
        err(Composition::new("render/entry.wgsl")
            .bind("pathlab::integrator", "integrator/none.wgsl"));
    assert!(e.contains("integrator/none.wgsl"), "{e}");
}
