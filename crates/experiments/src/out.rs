//! Small helpers for reporting into a [`Sink`].

use std::fmt::Display;

use somalab_core::{Error, Sink};

/// Hands a drawn figure to the sink under `file` (a trailing `.png` is dropped); a drawing
/// error names the figure.
pub(crate) fn figure<E: Display>(
    sink: &mut dyn Sink,
    file: impl AsRef<str>,
    png: Result<Vec<u8>, E>,
) -> Result<(), Error> {
    let file = file.as_ref();
    let name = file.strip_suffix(".png").unwrap_or(file);
    let png = png.map_err(|e| Error::Figure {
        name: name.into(),
        message: e.to_string(),
    })?;
    sink.figure(name, &png)
}
