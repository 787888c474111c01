//! Stacked time-history and scatter figures, PNG, with an embedded font (DejaVu Sans) so no
//! system font library is needed.

use anyhow::{anyhow, Result};
use plotters::prelude::*;
use std::path::Path;

/// One line of a panel.
pub struct Series {
    pub label: String,
    pub color: RGBColor,
    pub dashed: bool,
    pub points: Vec<(f64, f64)>,
}

/// One panel of a stacked figure.
pub struct Panel {
    pub y_label: String,
    pub series: Vec<Series>,
}

/// A vertical line across every panel at one x (an event: a fault, a run declared lost), named
/// in the top panel's legend.
pub struct Mark {
    pub x: f64,
    pub label: String,
    pub color: RGBColor,
    pub dashed: bool,
}

pub fn register_font() -> Result<()> {
    plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular()).map_err(|_| anyhow!("the embedded DejaVu Sans font did not load"))
}

fn bounds(points: impl Iterator<Item = (f64, f64)>) -> ((f64, f64), (f64, f64)) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for (x, y) in points.filter(|(x, y)| x.is_finite() && y.is_finite()) {
        (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
    }
    if !x0.is_finite() {
        return ((0.0, 1.0), (0.0, 1.0));
    }
    let pad = ((y1 - y0) * 0.05).max(1e-9 + y0.abs() * 1e-6);
    ((x0, x1.max(x0 + 1e-9)), (y0 - pad, y1 + pad))
}

/// Draws a figure into a file beside `path`, then renames it over `path`: a reader never sees
/// half a figure, and a symbolic link at `path` is replaced, never written through.
fn drawn(path: &Path, draw: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    let name = path.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    // The image encoder picks the format from the extension, so the temporary keeps it.
    let tmp = path.with_file_name(format!(".{name}.tmp.png"));
    let _ = std::fs::remove_file(&tmp);
    // A figure that cannot be drawn (a full disk) leaves no temporary behind, and says which.
    if let Err(e) = draw(&tmp) {
        let _ = std::fs::remove_file(&tmp);
        return Err(anyhow!("drawing {}: {e:#}", path.display()));
    }
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        anyhow!("writing {}: {e}", path.display())
    })
}

/// Panels stacked vertically over a shared x axis, with event lines across all of them.
pub fn stacked(path: &Path, title: &str, x_label: &str, panels: &[Panel], marks: &[Mark]) -> Result<()> {
    drawn(path, |path| stacked_into(path, title, x_label, panels, marks))
}

fn stacked_into(path: &Path, title: &str, x_label: &str, panels: &[Panel], marks: &[Mark]) -> Result<()> {
    let height = 60 + 260 * panels.len() as u32;
    let root = BitMapBackend::new(path, (1100, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
    let root = root.titled(title, ("sans-serif", 24)).map_err(|e| anyhow!("{e}"))?;
    let areas = root.split_evenly((panels.len(), 1));
    // One time axis for all panels (a run that ends early stops short on it).
    let ((x0, x1), _) = bounds(panels.iter().flat_map(|p| p.series.iter().flat_map(|s| s.points.iter().copied())));
    for (n, (area, panel)) in areas.iter().zip(panels).enumerate() {
        let (_, (y0, y1)) = bounds(panel.series.iter().flat_map(|s| s.points.iter().copied()));
        let mut chart = ChartBuilder::on(area).margin(10).x_label_area_size(35).y_label_area_size(80).build_cartesian_2d(x0..x1, y0..y1).map_err(|e| anyhow!("{e}"))?;
        chart.configure_mesh().x_desc(x_label).y_desc(&panel.y_label).label_style(("sans-serif", 15)).draw().map_err(|e| anyhow!("{e}"))?;
        for s in &panel.series {
            let style = ShapeStyle { color: s.color.to_rgba(), filled: false, stroke_width: if s.dashed { 1 } else { 2 } };
            let pts = s.points.iter().copied().filter(|(x, y)| x.is_finite() && y.is_finite());
            if s.dashed {
                chart.draw_series(DashedLineSeries::new(pts, 6, 4, style)).map_err(|e| anyhow!("{e}"))?.label(s.label.clone()).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
            } else {
                chart.draw_series(LineSeries::new(pts, style)).map_err(|e| anyhow!("{e}"))?.label(s.label.clone()).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
            }
        }
        for m in marks.iter().filter(|m| m.x.is_finite()) {
            let style = ShapeStyle { color: m.color.to_rgba(), filled: false, stroke_width: 2 };
            let line = [(m.x, y0), (m.x, y1)];
            let drawn = if m.dashed {
                chart.draw_series(DashedLineSeries::new(line, 8, 5, style)).map_err(|e| anyhow!("{e}"))?
            } else {
                chart.draw_series(LineSeries::new(line, style)).map_err(|e| anyhow!("{e}"))?
            };
            if n == 0 {
                drawn.label(m.label.clone()).legend(move |(x, y)| PathElement::new(vec![(x + 10, y - 6), (x + 10, y + 6)], style));
            }
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .position(SeriesLabelPosition::UpperLeft)
            .draw()
            .map_err(|e| anyhow!("{e}"))?;
    }
    root.present().map_err(|e| anyhow!("{e}"))?;
    Ok(())
}

/// One set of markers of a scatter figure.
pub struct Markers {
    pub label: String,
    pub color: RGBColor,
    pub size: u32,
    pub filled: bool,
    pub points: Vec<(f64, f64)>,
}

/// A scatter figure, with optional lines drawn underneath.
pub fn scatter(path: &Path, title: &str, x_label: &str, y_label: &str, lines: &[Series], markers: &[Markers], size: (u32, u32)) -> Result<()> {
    drawn(path, |path| scatter_into(path, title, x_label, y_label, lines, markers, size))
}

fn scatter_into(path: &Path, title: &str, x_label: &str, y_label: &str, lines: &[Series], markers: &[Markers], size: (u32, u32)) -> Result<()> {
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
    let all = lines.iter().flat_map(|s| s.points.iter().copied()).chain(markers.iter().flat_map(|m| m.points.iter().copied()));
    let ((x0, x1), (y0, y1)) = bounds(all);
    let px = (x1 - x0) * 0.05;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(80)
        .build_cartesian_2d((x0 - px)..(x1 + px), y0..y1)
        .map_err(|e| anyhow!("{e}"))?;
    chart.configure_mesh().x_desc(x_label).y_desc(y_label).label_style(("sans-serif", 15)).draw().map_err(|e| anyhow!("{e}"))?;
    for s in lines {
        let style = ShapeStyle { color: s.color.to_rgba(), filled: false, stroke_width: 2 };
        chart
            .draw_series(LineSeries::new(s.points.iter().copied(), style))
            .map_err(|e| anyhow!("{e}"))?
            .label(s.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
    }
    for m in markers {
        let style = ShapeStyle { color: m.color.to_rgba(), filled: m.filled, stroke_width: 2 };
        let size = m.size;
        let drawn = chart.draw_series(m.points.iter().map(|&(x, y)| Circle::new((x, y), size, style))).map_err(|e| anyhow!("{e}"))?;
        // Unlabelled markers (points on a labelled line) stay out of the legend.
        if !m.label.is_empty() {
            drawn.label(m.label.clone()).legend(move |(x, y)| Circle::new((x + 10, y), size, style));
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .position(SeriesLabelPosition::LowerRight)
        .draw()
        .map_err(|e| anyhow!("{e}"))?;
    root.present().map_err(|e| anyhow!("{e}"))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_figure_that_cannot_be_drawn_leaves_no_temporary_and_names_its_file() {
        let dir = std::env::temp_dir().join(format!("simbus-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("rms_alpha.png");
        // Half a figure written, then the disk is full.
        let e = drawn(&path, |tmp| {
            std::fs::write(tmp, b"\x89PNG half").unwrap();
            Err(anyhow!("No space left on device (os error 28)"))
        })
        .unwrap_err();
        assert!(e.to_string().contains("rms_alpha.png") && e.to_string().contains("No space left"), "{e}");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0, "nothing left in the folder");
        drawn(&path, |tmp| std::fs::write(tmp, b"figure").map_err(Into::into)).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"figure");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
