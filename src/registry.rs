//! Technique registries: one table per family (samplers, integrators, strategies), one line per
//! technique, and the only place besides the technique's own two files (a Rust file and a WGSL
//! file at mirrored paths, e.g. `src/sampler/sobol.rs` and `shaders/sampler/sobol.wgsl`) where
//! a technique is named.
//!
//! [`registry!`] turns the table into an enum with one variant per technique and everything that
//! is derived from it: `ALL`, `info()` (the technique's descriptor, defined in its own file),
//! `name()`, `FromStr` and `Display` by name, and clap's `ValueEnum` with each technique's help
//! text, so the command line's value lists, the preview's key cycling, `info` and the tests'
//! exhaustive tables all come from the table and cannot drift from it.

/// Declares a technique family. Each descriptor type must have `name: &'static str` (the name on
/// the command line and in files) and `help: &'static str` (one line for `--help`); one
/// technique is marked `#[default]`.
///
/// ```ignore
/// registry! {
///     /// Which sample placement a render uses.
///     pub enum SamplerKind: SamplerInfo, "sampler" {
///         #[default]
///         Independent => independent::SAMPLER,
///         Sobol => sobol::SAMPLER,
///     }
/// }
/// ```
#[macro_export]
macro_rules! registry {
    (
        $(#[$meta:meta])*
        $vis:vis enum $Enum:ident: $Info:ty, $family:literal {
            $( $(#[$vmeta:meta])* $Variant:ident => $info:path ),+ $(,)?
        }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
        $vis enum $Enum {
            $( $(#[$vmeta])* $Variant ),+
        }

        impl $Enum {
            /// Every technique of the family, in the registry's order.
            pub const ALL: &'static [$Enum] = &[$($Enum::$Variant),+];

            /// The technique's descriptor (defined in its own file).
            pub fn info(self) -> &'static $Info {
                match self {
                    $($Enum::$Variant => &$info),+
                }
            }

            /// Its name on the command line and in files.
            pub fn name(self) -> &'static str {
                self.info().name
            }

            /// The names of the whole family, comma-separated (for messages).
            pub fn names() -> String {
                Self::ALL.iter().map(|t| t.name()).collect::<Vec<_>>().join(", ")
            }
        }

        impl std::str::FromStr for $Enum {
            type Err = String;
            fn from_str(s: &str) -> Result<Self, String> {
                Self::ALL
                    .iter()
                    .copied()
                    .find(|t| t.name() == s)
                    .ok_or_else(|| {
                        format!(concat!("unknown ", $family, " '{}': expected one of {}"), s, Self::names())
                    })
            }
        }

        impl std::fmt::Display for $Enum {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.name())
            }
        }

        impl clap::ValueEnum for $Enum {
            fn value_variants<'a>() -> &'a [Self] {
                Self::ALL
            }
            fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
                Some(clap::builder::PossibleValue::new(self.name()).help(self.info().help))
            }
        }
    };
}
