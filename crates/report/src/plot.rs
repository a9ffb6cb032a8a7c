//! Response plots: time histories as SVG, one panel per variable with its unit, drawn with
//! plotters.

use plotters::prelude::*;
use thiserror::Error;

/// One plotted variable: its name, its unit and its values at the plot's times.
#[derive(Debug, Clone, Copy)]
pub struct Series<'a> {
    /// The variable's name (`Pa`, `Xm_dot`).
    pub name: &'a str,
    /// Its SI unit (`Pa`, `m·s^-1`), shown on the axis; empty when unknown.
    pub unit: &'a str,
    /// Its values, one per time.
    pub values: &'a [f64],
}

/// Why a plot could not be drawn.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum PlotError {
    /// Nothing to plot.
    #[error("nothing to plot: no series or no times")]
    Empty,
    /// A series has a different length from the times.
    #[error("series `{name}` has {found} values for {expected} times")]
    Length {
        /// The series.
        name: String,
        /// The number of times.
        expected: usize,
        /// Its number of values.
        found: usize,
    },
    /// The drawing back end failed.
    #[error("drawing failed: {0}")]
    Drawing(String),
}

pub(crate) const PANEL_HEIGHT: u32 = 220;
pub(crate) const WIDTH: u32 = 760;
pub(crate) const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

/// An SVG of each series against time `t` (seconds), stacked panels sharing the time axis,
/// titled `title`. Non-finite values are left out of the lines.
pub fn response_svg(
    title: &str,
    times: &[f64],
    series: &[Series<'_>],
) -> Result<String, PlotError> {
    if series.is_empty() || times.is_empty() {
        return Err(PlotError::Empty);
    }
    for s in series {
        if s.values.len() != times.len() {
            return Err(PlotError::Length {
                name: s.name.to_string(),
                expected: times.len(),
                found: s.values.len(),
            });
        }
    }
    let height = 40 + PANEL_HEIGHT * series.len() as u32;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, height)).into_drawing_area();
        draw(&root, title, times, series).map_err(|e| PlotError::Drawing(e.to_string()))?;
        root.present()
            .map_err(|e| PlotError::Drawing(e.to_string()))?;
    }
    Ok(svg)
}

pub(crate) type Area<'a> = DrawingArea<SVGBackend<'a>, plotters::coord::Shift>;
pub(crate) type DrawResult = Result<(), DrawingAreaErrorKind<std::io::Error>>;

fn draw(root: &Area<'_>, title: &str, times: &[f64], series: &[Series<'_>]) -> DrawResult {
    root.fill(&WHITE)?;
    let root = root.titled(title, ("sans-serif", 18))?;
    let panels = root.split_evenly((series.len(), 1));
    let (t0, t1) = range(times);
    for (i, (panel, s)) in panels.iter().zip(series).enumerate() {
        let (y0, y1) = range(s.values);
        let label = if s.unit.is_empty() {
            s.name.to_string()
        } else {
            format!("{} [{}]", s.name, s.unit)
        };
        let mut chart = ChartBuilder::on(panel)
            .margin(8)
            .x_label_area_size(30)
            .y_label_area_size(80)
            .build_cartesian_2d(t0..t1, y0..y1)?;
        chart
            .configure_mesh()
            .x_desc("t [s]")
            .y_desc(label)
            .y_label_formatter(&|v| format_tick(*v))
            .x_label_formatter(&|v| format_tick(*v))
            .draw()?;
        let colour = COLOURS[i % COLOURS.len()];
        let points = times
            .iter()
            .zip(s.values)
            .filter(|(t, v)| t.is_finite() && v.is_finite())
            .map(|(&t, &v)| (t, v));
        chart.draw_series(LineSeries::new(points, colour.stroke_width(2)))?;
    }
    Ok(())
}

/// The finite range of `values`, widened a little (and made non-empty for constants).
pub(crate) fn range(values: &[f64]) -> (f64, f64) {
    let finite = values.iter().copied().filter(|v| v.is_finite());
    let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    if span <= f64::EPSILON * hi.abs().max(1e-300) {
        let pad = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
        return (lo - pad, hi + pad);
    }
    (lo - 0.05 * span, hi + 0.05 * span)
}

/// Tick labels with 3 significant digits, in engineering-friendly exponent form when large.
pub(crate) fn format_tick(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-3..1e4).contains(&a) {
        let text = format!("{v:.4}");
        let text = text.trim_end_matches('0').trim_end_matches('.');
        text.to_string()
    } else {
        format!("{v:.2e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_panel_per_series_with_units_in_the_labels() {
        let times: Vec<f64> = (0..50).map(|i| f64::from(i) * 0.01).collect();
        let p: Vec<f64> = times
            .iter()
            .map(|t| 1e7 * (1.0 - (-t * 20.0).exp()))
            .collect();
        let v: Vec<f64> = times.iter().map(|t| 0.1 * t).collect();
        let svg = response_svg(
            "valve–cylinder",
            &times,
            &[
                Series {
                    name: "Pa",
                    unit: "Pa",
                    values: &p,
                },
                Series {
                    name: "Xm_dot",
                    unit: "m·s^-1",
                    values: &v,
                },
            ],
        )
        .unwrap();
        assert!(svg.starts_with("<svg"), "{}", &svg[..80]);
        assert!(svg.contains("Pa [Pa]"));
        assert!(svg.contains("Xm_dot [m·s^-1]"));
        assert!(svg.contains("t [s]"));
        // Axes and ticks are black polylines; each series is one coloured polyline.
        assert_eq!(
            svg.matches(r##"stroke="#1F77B4""##).count(),
            1,
            "one line for Pa"
        );
        assert_eq!(
            svg.matches(r##"stroke="#D62728""##).count(),
            1,
            "one line for Xm_dot"
        );
    }

    #[test]
    fn bad_input_is_an_error_not_a_panic() {
        assert_eq!(response_svg("x", &[], &[]), Err(PlotError::Empty));
        let err = response_svg(
            "x",
            &[0.0, 1.0],
            &[Series {
                name: "a",
                unit: "",
                values: &[1.0],
            }],
        );
        assert_eq!(
            err.unwrap_err().to_string(),
            "series `a` has 1 values for 2 times"
        );
        let nan = response_svg(
            "x",
            &[0.0, 1.0],
            &[Series {
                name: "a",
                unit: "",
                values: &[f64::NAN, f64::NAN],
            }],
        );
        assert!(nan.is_ok());
    }

    #[test]
    fn ticks_are_short() {
        assert_eq!(format_tick(0.05), "0.05");
        assert_eq!(format_tick(14e6), "1.40e7");
        assert_eq!(format_tick(0.0), "0");
    }
}

/// One curve of an overlay plot: a label (the point's varied values, `B = 1380 MPa`) and its
/// values at the plot's times.
#[derive(Debug, Clone, Copy)]
pub struct Curve<'a> {
    /// The legend label.
    pub label: &'a str,
    /// Its values, one per time.
    pub values: &'a [f64],
}

/// An SVG of one variable for several runs on one panel against time `t` (seconds), one line
/// per curve with a legend (the view of the book's Fig. 8.4c: the pressure response for
/// B = 1380, 1035 and 518 MPa). Non-finite values are left out of the lines.
pub fn overlay_svg(
    title: &str,
    variable: Series<'_>,
    times: &[f64],
    curves: &[Curve<'_>],
) -> Result<String, PlotError> {
    if curves.is_empty() || times.is_empty() {
        return Err(PlotError::Empty);
    }
    for c in curves {
        if c.values.len() != times.len() {
            return Err(PlotError::Length {
                name: c.label.to_string(),
                expected: times.len(),
                found: c.values.len(),
            });
        }
    }
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, 480)).into_drawing_area();
        draw_overlay(&root, title, variable, times, curves)
            .map_err(|e| PlotError::Drawing(e.to_string()))?;
        root.present()
            .map_err(|e| PlotError::Drawing(e.to_string()))?;
    }
    Ok(svg)
}

fn draw_overlay(
    root: &Area<'_>,
    title: &str,
    variable: Series<'_>,
    times: &[f64],
    curves: &[Curve<'_>],
) -> DrawResult {
    root.fill(&WHITE)?;
    let root = root.titled(title, ("sans-serif", 18))?;
    let (t0, t1) = range(times);
    let all: Vec<f64> = curves
        .iter()
        .flat_map(|c| c.values.iter().copied())
        .collect();
    let (y0, y1) = range(&all);
    let label = if variable.unit.is_empty() {
        variable.name.to_string()
    } else {
        format!("{} [{}]", variable.name, variable.unit)
    };
    let mut chart = ChartBuilder::on(&root)
        .margin(8)
        .x_label_area_size(30)
        .y_label_area_size(80)
        .build_cartesian_2d(t0..t1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc(label)
        .y_label_formatter(&|v| format_tick(*v))
        .x_label_formatter(&|v| format_tick(*v))
        .draw()?;
    for (i, c) in curves.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        let points = times
            .iter()
            .zip(c.values)
            .filter(|(t, v)| t.is_finite() && v.is_finite())
            .map(|(&t, &v)| (t, v));
        chart
            .draw_series(LineSeries::new(points, colour.stroke_width(2)))?
            .label(c.label)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

#[cfg(test)]
mod overlay_tests {
    use super::*;

    #[test]
    fn one_line_and_one_legend_entry_per_curve() {
        let times: Vec<f64> = (0..50).map(|i| f64::from(i) * 0.01).collect();
        let curve =
            |b: f64| -> Vec<f64> { times.iter().map(|t| 1e7 * (1.0 - (-t * b).exp())).collect() };
        let (a, b, c) = (curve(10.0), curve(20.0), curve(40.0));
        let labels = ["B = 518 MPa", "B = 1035 MPa", "B = 1380 MPa"];
        let curves: Vec<Curve<'_>> = labels
            .iter()
            .zip([&a, &b, &c])
            .map(|(label, values)| Curve { label, values })
            .collect();
        let variable = Series {
            name: "Pp",
            unit: "Pa",
            values: &[],
        };
        let svg = overlay_svg("pump pressure", variable, &times, &curves).unwrap();
        for label in labels {
            assert!(svg.contains(label), "{label}");
        }
        assert!(svg.contains("Pp [Pa]"));
        // Each curve: its line and its legend sample, in its own colour.
        for colour in [
            r##"stroke="#1F77B4""##,
            r##"stroke="#D62728""##,
            r##"stroke="#2CA02C""##,
        ] {
            assert_eq!(svg.matches(colour).count(), 2, "{colour}");
        }
        assert_eq!(
            overlay_svg("x", variable, &times, &[]),
            Err(PlotError::Empty)
        );
        let short = [Curve {
            label: "p",
            values: &a[..3],
        }];
        assert!(matches!(
            overlay_svg("x", variable, &times, &short),
            Err(PlotError::Length { .. })
        ));
    }
}
