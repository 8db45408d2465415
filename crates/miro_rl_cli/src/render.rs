//! PNG output: renders the hand-made SVG with resvg, using the system's fonts.

use resvg::tiny_skia::{Pixmap, Transform};
use resvg::usvg;

/// The family the plots ask for first (Debian's `fonts-dejavu-core`).
const PREFERRED_FAMILY: &str = "DejaVu Sans";

/// Why an SVG could not become a PNG.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error("cannot read the SVG")]
    Svg(#[source] usvg::Error),
    #[error("cannot make a {0}x{1} picture")]
    Size(u32, u32),
    #[error("cannot encode the PNG")]
    Encode(#[source] Box<dyn std::error::Error + Send + Sync>),
}

/// A rendered PNG and anything the caller should warn about.
#[derive(Debug, Clone)]
pub struct Png {
    pub bytes: Vec<u8>,
    pub warnings: Vec<String>,
}

/// Renders `svg` to PNG at `scale` (2.0 gives a sharp picture at twice the SVG's size).
/// Without any system font the picture is still drawn, without its text, and a warning says so.
pub fn svg_to_png(svg: &str, scale: f32) -> Result<Png, RenderError> {
    let mut opt = usvg::Options::default();
    let mut warnings = Vec::new();
    {
        let db = opt.fontdb_mut();
        db.load_system_fonts();
        if db.is_empty() {
            warnings.push(
                "no system fonts found: the PNG is drawn without its text \
                 (install a font, e.g. Debian's fonts-dejavu-core)"
                    .to_string(),
            );
        } else if !db.faces().any(|f| f.families.iter().any(|(name, _)| name == PREFERRED_FAMILY)) {
            // The SVG's font list ends in the generic `sans-serif`: point it at a font we have.
            let fallback = db.faces().find_map(|f| f.families.first().map(|(n, _)| n.clone()));
            if let Some(name) = fallback {
                db.set_sans_serif_family(name);
            }
        }
    }
    let tree = usvg::Tree::from_str(svg, &opt).map_err(RenderError::Svg)?;
    let size = tree.size();
    let (w, h) = ((size.width() * scale).ceil() as u32, (size.height() * scale).ceil() as u32);
    let mut pixmap = Pixmap::new(w.max(1), h.max(1)).ok_or(RenderError::Size(w, h))?;
    resvg::render(&tree, Transform::from_scale(scale, scale), &mut pixmap.as_mut());
    let bytes = pixmap.encode_png().map_err(|e| RenderError::Encode(e.into()))?;
    Ok(Png { bytes, warnings })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_a_png() {
        let svg = r#"<svg xmlns="http://www.w3.org/2000/svg" width="20" height="10"><rect width="20" height="10" fill="red"/></svg>"#;
        let png = svg_to_png(svg, 2.0).unwrap();
        assert_eq!(&png.bytes[..8], b"\x89PNG\r\n\x1a\n");
    }

    #[test]
    fn bad_svg_is_an_error() {
        let e = svg_to_png("<not svg", 1.0).unwrap_err();
        assert!(matches!(e, RenderError::Svg(_)), "{e:?}");
        assert!(miro_rl_core::error::Chain(&e).to_string().starts_with("cannot read the SVG: "), "{e}");
    }
}
