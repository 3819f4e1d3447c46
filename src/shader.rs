//! WGSL composition: every kernel is built from the modules under `shaders/`, each of which
//! names itself with `#define_import_path` and declares what it uses with `#import`
//! (naga_oil, bevy's shader composer, on the naga version wgpu uses). Nothing is joined as
//! strings in a hand-kept order: a kernel names its root file, and the composer follows the
//! imports.
//!
//! # Interfaces
//! Where several files implement one interface they share one import path: every sampler file
//! starts with `#define_import_path pathlab::sampler`, every integrator with
//! `pathlab::integrator`, every strategy with `pathlab::strategy`, both ray casters with
//! `pathlab::trace`. Code that imports `pathlab::sampler::{Sampler, sampler_start}` works with
//! any sampler; the kernel [`Composition::bind`]s the interface to the one file it uses (the
//! technique registries say which file that is, see `src/registry.rs`). A name that one file
//! defines needs no binding.
//!
//! # Specialisation
//! One mechanism: shader defs. `#ifdef NAME` / `#if NAME == value` keep or drop code, and
//! `#{NAME}` puts a value in the source (e.g. the brute-force triangle count). Constants that
//! Rust and WGSL share come from here ([`shared_defs`]) so that they have one source.

use anyhow::{anyhow, bail, Result};
use naga_oil::compose::{
    ComposableModuleDescriptor, Composer, NagaModuleDescriptor, ShaderDefValue, ShaderLanguage,
    ShaderType,
};
use std::collections::{BTreeMap, HashMap, HashSet};
use std::sync::LazyLock;

mod files {
    include!(concat!(env!("OUT_DIR"), "/shaders.rs"));
}

/// A shader def's value.
pub type Def = ShaderDefValue;

/// Samples per pixel one workgroup traces: its SIMD lanes (the WGSL `LANES`).
pub const LANES: u32 = 8;

/// The defs every composition gets: constants shared by Rust and WGSL.
pub fn shared_defs() -> Vec<(String, Def)> {
    vec![
        ("LANES".into(), Def::UInt(LANES)),
        // The BVH traversal's stack holds one entry per level.
        ("BVH_MAX_DEPTH".into(), Def::UInt(crate::bvh::MAX_DEPTH)),
        // What the samplers and their Rust twins must agree on.
        (
            "STRATA_KEY_TAG".into(),
            Def::UInt(crate::sampler::strata::KEY_TAG),
        ),
        (
            "STRATA_MAX_TOTAL".into(),
            Def::UInt(crate::sampler::strata::MAX_TOTAL),
        ),
        (
            "GRID_MAX_TOTAL".into(),
            Def::UInt(crate::sampler::grid::MAX_TOTAL),
        ),
        (
            "SOBOL_SEED_TAG".into(),
            Def::UInt(crate::sampler::sobol::SEED_TAG),
        ),
    ]
}

/// The source of `shaders/<path>`.
pub fn source(path: &str) -> Result<&'static str> {
    files::FILES
        .iter()
        .find(|(p, _)| *p == path)
        .map(|(_, s)| *s)
        .ok_or_else(|| anyhow!("no shader file shaders/{path}"))
}

/// Every file under `shaders/`, by path.
pub fn files() -> impl Iterator<Item = (&'static str, &'static str)> {
    files::FILES.iter().copied()
}

/// Import path → the files that define it (`#define_import_path`), and each file's imports.
struct Library {
    defined_by: BTreeMap<String, Vec<&'static str>>,
    imports: HashMap<&'static str, Vec<String>>,
}

static LIBRARY: LazyLock<Library> = LazyLock::new(|| {
    let mut defined_by: BTreeMap<String, Vec<&'static str>> = BTreeMap::new();
    let mut imports = HashMap::new();
    for (path, src) in files() {
        let (name, imp, _) = naga_oil::compose::get_preprocessor_data(src);
        if let Some(name) = name {
            defined_by.entry(name).or_default().push(path);
        }
        imports.insert(path, imp.into_iter().map(|i| i.import).collect());
    }
    Library {
        defined_by,
        imports,
    }
});

/// The import paths that name an interface: defined by more than one file, so a kernel must
/// bind them.
pub fn interfaces() -> Vec<(String, Vec<&'static str>)> {
    LIBRARY
        .defined_by
        .iter()
        .filter(|(_, f)| f.len() > 1)
        .map(|(n, f)| (n.clone(), f.clone()))
        .collect()
}

/// The root of a composition: a file under `shaders/`, or a source given inline (tests).
#[derive(Clone, Debug)]
pub enum Root {
    File(&'static str),
    Inline { label: String, source: String },
}

/// What a kernel is made of: its root, the file bound to each interface it uses, its defs, and
/// the data modules made for it (generated WGSL of constants, without imports).
#[derive(Clone, Debug)]
pub struct Composition {
    pub root: Root,
    bindings: BTreeMap<String, &'static str>,
    defs: BTreeMap<String, Def>,
    /// Import path → (label, WGSL source).
    sources: BTreeMap<String, (String, String)>,
}

/// A composed kernel: the naga module wgpu builds its pipeline from.
pub struct Kernel {
    pub label: String,
    pub module: naga::Module,
    /// naga's analysis of the module, made once when it is composed.
    info: naga::valid::ModuleInfo,
}

impl Composition {
    pub fn new(root: &'static str) -> Self {
        Composition {
            root: Root::File(root),
            bindings: BTreeMap::new(),
            defs: shared_defs().into_iter().collect(),
            sources: BTreeMap::new(),
        }
    }

    pub fn inline(label: &str, source: &str) -> Self {
        Composition {
            root: Root::Inline {
                label: label.into(),
                source: source.into(),
            },
            ..Composition::new("")
        }
    }

    /// Implements the interface `import` (e.g. `pathlab::sampler`) by `shaders/<path>`.
    pub fn bind(mut self, import: &str, path: &'static str) -> Self {
        self.bindings.insert(import.into(), path);
        self
    }

    /// Provides the module `import` from `source`, generated WGSL that imports nothing (the
    /// constants of a scene, e.g. the brute-force triangles); `label` names it in messages.
    /// Replaces an earlier source for the same import.
    pub fn source(mut self, import: &str, label: &str, source: String) -> Self {
        self.sources.insert(import.into(), (label.into(), source));
        self
    }

    /// Sets a shader def (a bool def is set only when true: `#ifdef` tests presence).
    pub fn def(mut self, name: &str, value: Def) -> Self {
        match value {
            Def::Bool(false) => {
                self.defs.remove(name);
            }
            v => {
                self.defs.insert(name.into(), v);
            }
        }
        self
    }

    /// `def(name, Bool(on))`.
    pub fn flag(self, name: &str, on: bool) -> Self {
        self.def(name, Def::Bool(on))
    }

    /// A short description: the root, the bound files and the defs (for messages and `info`).
    pub fn label(&self) -> String {
        let root = match &self.root {
            Root::File(p) => p.to_string(),
            Root::Inline { label, .. } => label.clone(),
        };
        let mut parts = vec![root];
        parts.extend(self.bindings.values().map(|p| p.to_string()));
        parts.extend(self.sources.values().map(|(label, _)| label.clone()));
        parts.extend(
            self.defs
                .iter()
                .filter(|(k, _)| !shared_defs().iter().any(|(n, _)| n == *k))
                .map(|(k, v)| match v {
                    Def::Bool(_) => k.clone(),
                    Def::Int(i) => format!("{k}={i}"),
                    Def::UInt(u) => format!("{k}={u}"),
                }),
        );
        parts.join(" ")
    }

    /// The file that import path `name` resolves to here.
    fn resolve(&self, name: &str, from: &str) -> Result<&'static str> {
        if let Some(p) = self.bindings.get(name) {
            return Ok(p);
        }
        match LIBRARY.defined_by.get(name).map(|v| v.as_slice()) {
            Some([one]) => Ok(one),
            Some(many) => bail!(
                "{from} imports the interface {name}, which {} files implement ({}); the kernel \
                 must bind one",
                many.len(),
                many.join(", ")
            ),
            None => bail!("{from} imports {name}, which no file under shaders/ defines"),
        }
    }

    /// The modules the root needs, dependencies first, as (import path, file).
    fn modules(
        &self,
        root_imports: &[String],
        root_label: &str,
    ) -> Result<Vec<(String, &'static str)>> {
        fn visit(
            c: &Composition,
            name: &str,
            from: &str,
            stack: &mut Vec<String>,
            out: &mut Vec<(String, &'static str)>,
        ) -> Result<()> {
            if out.iter().any(|(n, _)| n == name) || c.sources.contains_key(name) {
                return Ok(());
            }
            if stack.iter().any(|n| n == name) {
                bail!("import cycle: {} → {name}", stack.join(" → "));
            }
            let file = c.resolve(name, from)?;
            stack.push(name.to_string());
            for dep in &LIBRARY.imports[file] {
                visit(c, dep, &format!("shaders/{file}"), stack, out)?;
            }
            stack.pop();
            out.push((name.to_string(), file));
            Ok(())
        }
        let mut out = Vec::new();
        for name in root_imports {
            visit(self, name, root_label, &mut Vec::new(), &mut out)?;
        }
        Ok(out)
    }

    /// Composes and validates the kernel.
    pub fn compose(&self) -> Result<Kernel> {
        for (import, path) in &self.bindings {
            source(path).map_err(|e| anyhow!("{}: binding {import}: {e}", self.label()))?;
        }
        let (root_label, root_source) = match &self.root {
            Root::File(p) => (format!("shaders/{p}"), source(p)?.to_string()),
            Root::Inline { label, source } => (label.clone(), source.clone()),
        };
        let (_, root_imports, _) = naga_oil::compose::get_preprocessor_data(&root_source);
        let root_imports: Vec<String> = root_imports.into_iter().map(|i| i.import).collect();
        // 64-bit integers parse and validate; a kernel uses them only where the device has them
        // (shader def BVH_INT64, set from GpuContext::int64).
        let mut composer =
            Composer::default().with_capabilities(naga::valid::Capabilities::SHADER_INT64);
        let defs: HashMap<String, Def> = self.defs.clone().into_iter().collect();
        let mut add = |name: &str, path: &str, src: &str| -> Result<()> {
            let added = composer.add_composable_module(ComposableModuleDescriptor {
                source: src,
                file_path: path,
                language: ShaderLanguage::Wgsl,
                as_name: Some(name.to_string()),
                additional_imports: &[],
                shader_defs: HashMap::new(),
            });
            match added {
                Ok(_) => Ok(()),
                Err(e) => bail!("{}", e.emit_to_string(&composer)),
            }
        };
        // Generated modules import nothing, so they go first.
        for (name, (label, src)) in &self.sources {
            add(name, label, src)?;
        }
        for (name, file) in self.modules(&root_imports, &root_label)? {
            add(&name, &format!("shaders/{file}"), source(file)?)?;
        }
        let made = composer.make_naga_module(NagaModuleDescriptor {
            source: &root_source,
            file_path: &root_label,
            shader_type: ShaderType::Wgsl,
            shader_defs: defs,
            additional_imports: &[],
        });
        let module = match made {
            Ok(m) => readable(m),
            Err(e) => bail!("{}", e.emit_to_string(&composer)),
        };
        let label = self.label();
        let info = analyse(&label, &module)?;
        Ok(Kernel {
            label,
            module,
            info,
        })
    }
}

impl Kernel {
    /// The module validated again (wgpu does the same when it builds the pipeline).
    pub fn validate(&self) -> Result<()> {
        analyse(&self.label, &self.module).map(|_| ())
    }

    /// The composed kernel written back as one WGSL source (what `bench` and `info` measure in
    /// bytes; without the comments of the modules).
    pub fn wgsl(&self) -> Result<String> {
        naga::back::wgsl::write_string(
            &self.module,
            &self.info,
            naga::back::wgsl::WriterFlags::empty(),
        )
        .map_err(|e| anyhow!("{}: cannot write WGSL: {e}", self.label))
    }

    /// The struct type named `name` in the source (undecorated), with its members' (name,
    /// offset) and its size: what the layout tests compare with the Rust twins.
    pub fn struct_layout(&self, name: &str) -> Option<(Vec<(String, u32)>, u32)> {
        for (_, ty) in self.module.types.iter() {
            let Some(n) = ty.name.as_deref() else {
                continue;
            };
            if undecorate(n) != name {
                continue;
            }
            if let naga::TypeInner::Struct { members, span } = &ty.inner {
                let m = members
                    .iter()
                    .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
                    .collect();
                return Some((m, *span));
            }
        }
        None
    }

    /// The (group, binding) pairs entry point `entry` uses: what wgpu's derived layout holds, so
    /// what a bind group for it must contain (no more: unused bindings are not in the layout).
    pub fn used_bindings(&self, entry: &str) -> Result<Vec<(u32, u32)>> {
        let index = self
            .module
            .entry_points
            .iter()
            .position(|e| e.name == entry)
            .ok_or_else(|| anyhow!("{}: no entry point {entry}", self.label))?;
        let ep = self.info.get_entry_point(index);
        let mut out: Vec<(u32, u32)> = self
            .module
            .global_variables
            .iter()
            .filter(|(h, _)| !ep[*h].is_empty())
            .filter_map(|(_, g)| g.binding.as_ref().map(|b| (b.group, b.binding)))
            .collect();
        out.sort_unstable();
        Ok(out)
    }

    /// Whether a global variable (a binding) named `name` is in the kernel.
    pub fn has_global(&self, name: &str) -> bool {
        self.module
            .global_variables
            .iter()
            .any(|(_, g)| g.name.as_deref().is_some_and(|n| undecorate(n) == name))
    }

    /// Whether a function named `name` is in the kernel.
    pub fn has_function(&self, name: &str) -> bool {
        self.module
            .functions
            .iter()
            .any(|(_, f)| f.name.as_deref().is_some_and(|n| undecorate(n) == name))
    }
}

/// Validates `module` (as wgpu will when it builds the pipeline) and returns naga's analysis.
fn analyse(label: &str, module: &naga::Module) -> Result<naga::valid::ModuleInfo> {
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::SHADER_INT64,
    )
    .validate(module)
    .map_err(|e| anyhow!("{label}: {}", e.emit_to_string("")))
}

/// The module with naga_oil's module decorations taken off every name that stays unique without
/// it (types, constants, globals, functions), so that the written WGSL, validation messages and
/// the driver's debug names read as the source does. Names that would collide keep their
/// decoration.
fn readable(mut module: naga::Module) -> naga::Module {
    let mut taken: HashSet<String> = HashSet::new();
    // Types live in a UniqueArena: rebuild it in the same order (same handles; distinct names
    // keep distinct types from merging).
    let type_names = plan_names(
        module.types.iter().map(|(_, t)| t.name.clone()).collect(),
        &mut taken,
    );
    let mut types = naga::UniqueArena::new();
    for ((h, t), name) in module.types.iter().zip(type_names) {
        let span = module.types.get_span(h);
        let handle = types.insert(
            naga::Type {
                name,
                inner: t.inner.clone(),
            },
            span,
        );
        debug_assert_eq!(handle, h);
    }
    if types.len() == module.types.len() {
        module.types = types;
    }
    rename_items(&mut module.constants, |c| &mut c.name, &mut taken);
    rename_items(&mut module.global_variables, |g| &mut g.name, &mut taken);
    rename_items(&mut module.functions, |f| &mut f.name, &mut taken);
    module
}

/// The undecorated name for each of `names` that stays unique among `taken` (which it extends);
/// the decorated name otherwise. Undecorated names already present (the root's own items) are
/// taken first.
fn plan_names(names: Vec<Option<String>>, taken: &mut HashSet<String>) -> Vec<Option<String>> {
    for n in names.iter().flatten() {
        if undecorate(n) == n {
            taken.insert(n.clone());
        }
    }
    names
        .into_iter()
        .map(|n| {
            n.map(|n| {
                let plain = undecorate(&n).to_string();
                if plain != n && taken.insert(plain.clone()) {
                    plain
                } else {
                    n
                }
            })
        })
        .collect()
}

/// [`plan_names`] applied to the items of one arena.
fn rename_items<T>(
    arena: &mut naga::Arena<T>,
    name: fn(&mut T) -> &mut Option<String>,
    taken: &mut HashSet<String>,
) {
    let names = plan_names(
        arena.iter_mut().map(|(_, x)| name(x).clone()).collect(),
        taken,
    );
    for ((_, x), n) in arena.iter_mut().zip(names) {
        *name(x) = n;
    }
}

/// A composed item's name without the module decoration naga_oil adds (`nameX_naga_oil_mod_…X`).
pub fn undecorate(name: &str) -> &str {
    match name.find("X_naga_oil_mod_X") {
        Some(i) => &name[..i],
        None => name,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_file_names_itself_and_its_imports_resolve() {
        for (path, src) in files() {
            let (name, _, _) = naga_oil::compose::get_preprocessor_data(src);
            // Roots (entry points) need no name; every other module has one.
            let root = src.contains("@compute") || src.contains("@vertex");
            assert!(
                root || name.is_some(),
                "shaders/{path} has no #define_import_path"
            );
        }
        assert!(interfaces()
            .iter()
            .any(|(n, f)| n == "pathlab::sampler" && f.len() >= 6));
    }

    #[test]
    fn an_unbound_interface_is_an_error_naming_its_files() {
        let e = Composition::inline(
            "t",
            "#import pathlab::sampler::Sampler\nfn f(s: Sampler) {}\n@compute @workgroup_size(1) fn main() {}",
        )
            .compose()
            .err()
            .unwrap()
            .to_string();
        assert!(
            e.contains("pathlab::sampler") && e.contains("sampler/sobol.wgsl"),
            "{e}"
        );
        let e = Composition::inline(
            "t",
            "#import pathlab::nothing::x\n@compute @workgroup_size(1) fn main() { x(); }",
        )
        .compose()
        .err()
        .unwrap()
        .to_string();
        assert!(e.contains("no file under shaders/"), "{e}");
    }
}
