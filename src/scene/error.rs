//! Errors met while loading a scene. Each names the file and, where there is one, the glTF
//! element at fault (e.g. `accessors[3]`, `nodes[7]`), so a user can find it in the file.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The OS error is part of the message (and deliberately not a `source()`), so that both
    /// `{}` and anyhow's `{:#}` print it exactly once.
    #[error("{path}: cannot read the file: {error}")]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },

    #[error("{path}: not a valid glTF 2.0 file: {message}")]
    Format { path: PathBuf, message: String },

    /// A problem with one element of the file, e.g. `element = "accessors[3]"`.
    #[error("{path}: {element}: {message}")]
    Element {
        path: PathBuf,
        element: String,
        message: String,
    },

    #[error("{path}: the scene has no triangles to render")]
    NoTriangles { path: PathBuf },

    #[error("{scene}: no camera {index} (the scene has {count})")]
    NoSuchCamera {
        scene: String,
        index: usize,
        count: usize,
    },
}

impl LoadError {
    pub fn element(
        path: impl Into<PathBuf>,
        element: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        LoadError::Element {
            path: path.into(),
            element: element.into(),
            message: message.into(),
        }
    }
}
