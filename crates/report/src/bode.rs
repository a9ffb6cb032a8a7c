//! The Bode plot: magnitude (dB) and phase (degrees) of a frequency response against the
//! frequency on a log scale, two panels, drawn with plotters like the response plots.

use crate::plot::{Area, COLOURS, DrawResult, PANEL_HEIGHT, PlotError, WIDTH, format_tick, range};
use plotters::prelude::*;

/// One frequency response to plot: what it is and its points.
#[derive(Debug, Clone, Copy)]
pub struct BodeSeries<'a> {
    /// The input's name (`Xv`).
    pub input: &'a str,
    /// The output's name (`Xm_dot`).
    pub output: &'a str,
    /// The unit of the gain, output over input (`m·s^-1/m`); empty when unknown.
    pub unit: &'a str,
    /// The frequencies, Hz, increasing and positive.
    pub frequencies_hz: &'a [f64],
    /// `20·log10 |G|` at each frequency, dB.
    pub magnitude_db: &'a [f64],
    /// The phase at each frequency, degrees.
    pub phase_deg: &'a [f64],
}

/// An SVG of `series`: the magnitude in dB (re 1 SI unit of output per SI unit of input) over
/// the phase in degrees, sharing a log frequency axis in Hz, titled `title`. Non-finite
/// values are left out of the lines.
///
/// # Errors
/// [`PlotError::Empty`] without points, [`PlotError::Length`] when the three lists differ in
/// length, [`PlotError::Drawing`] when a frequency is not positive or the back end fails.
pub fn bode_svg(title: &str, series: &BodeSeries<'_>) -> Result<String, PlotError> {
    let n = series.frequencies_hz.len();
    if n == 0 {
        return Err(PlotError::Empty);
    }
    for (name, values) in [
        ("magnitude", series.magnitude_db),
        ("phase", series.phase_deg),
    ] {
        if values.len() != n {
            return Err(PlotError::Length {
                name: name.to_string(),
                expected: n,
                found: values.len(),
            });
        }
    }
    if let Some(f) = series
        .frequencies_hz
        .iter()
        .find(|f| !(**f > 0.0 && f.is_finite()))
    {
        return Err(PlotError::Drawing(format!(
            "a log frequency axis needs positive frequencies, not {f} Hz"
        )));
    }
    let mut svg = String::new();
    {
        let root =
            SVGBackend::with_string(&mut svg, (WIDTH, 40 + 2 * PANEL_HEIGHT)).into_drawing_area();
        draw(&root, title, series).map_err(|e| PlotError::Drawing(e.to_string()))?;
        root.present()
            .map_err(|e| PlotError::Drawing(e.to_string()))?;
    }
    Ok(svg)
}

fn draw(root: &Area<'_>, title: &str, s: &BodeSeries<'_>) -> DrawResult {
    root.fill(&WHITE)?;
    let root = root.titled(title, ("sans-serif", 18))?;
    let panels = root.split_evenly((2, 1));
    let (f0, f1) = (
        s.frequencies_hz
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min),
        s.frequencies_hz.iter().copied().fold(0.0, f64::max),
    );
    let f1 = if f1 > f0 { f1 } else { f0 * 10.0 };
    let unit = if s.unit.is_empty() {
        String::new()
    } else {
        format!(" re 1 {}", s.unit)
    };
    let labels = [
        format!("|{} / {}| [dB{unit}]", s.output, s.input),
        "phase [°]".to_string(),
    ];
    for (i, (panel, values)) in panels.iter().zip([s.magnitude_db, s.phase_deg]).enumerate() {
        let (y0, y1) = range(values);
        let mut chart = ChartBuilder::on(panel)
            .margin(8)
            .x_label_area_size(30)
            .y_label_area_size(80)
            .build_cartesian_2d((f0..f1).log_scale(), y0..y1)?;
        chart
            .configure_mesh()
            .x_desc("f [Hz]")
            .y_desc(labels[i].as_str())
            .y_label_formatter(&|v| format_tick(*v))
            .x_label_formatter(&|v| format_tick(*v))
            .draw()?;
        let points = (s.frequencies_hz.iter().zip(values))
            .filter(|(f, v)| f.is_finite() && v.is_finite())
            .map(|(&f, &v)| (f, v));
        chart.draw_series(LineSeries::new(points, COLOURS[i].stroke_width(2)))?;
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn two_panels_with_units_on_a_log_axis() {
        let f: Vec<f64> = (0..40)
            .map(|k| 10f64.powf(-1.0 + 0.1 * f64::from(k)))
            .collect();
        // A first-order lag 1/(1 + jf/10): magnitude and phase by hand.
        let db: Vec<f64> = f
            .iter()
            .map(|f| -10.0 * (1.0 + (f / 10.0).powi(2)).log10())
            .collect();
        let phase: Vec<f64> = f.iter().map(|f| -(f / 10.0).atan().to_degrees()).collect();
        let series = BodeSeries {
            input: "Xv",
            output: "Xm_dot",
            unit: "s^-1",
            frequencies_hz: &f,
            magnitude_db: &db,
            phase_deg: &phase,
        };
        let svg = bode_svg("valve–cylinder", &series).unwrap();
        assert!(svg.starts_with("<svg"));
        assert!(svg.contains("|Xm_dot / Xv| [dB re 1 s^-1]"));
        assert!(svg.contains("phase [°]"));
        assert_eq!(svg.matches("f [Hz]").count(), 2);
        assert_eq!(
            svg.matches(r##"stroke="#1F77B4""##).count(),
            1,
            "the magnitude line"
        );
        assert_eq!(
            svg.matches(r##"stroke="#D62728""##).count(),
            1,
            "the phase line"
        );
    }

    #[test]
    fn bad_input_is_an_error() {
        let empty = BodeSeries {
            input: "u",
            output: "y",
            unit: "",
            frequencies_hz: &[],
            magnitude_db: &[],
            phase_deg: &[],
        };
        assert_eq!(bode_svg("x", &empty), Err(PlotError::Empty));
        let short = BodeSeries {
            frequencies_hz: &[1.0, 2.0],
            magnitude_db: &[0.0],
            phase_deg: &[0.0, 0.0],
            ..empty
        };
        assert_eq!(
            bode_svg("x", &short).unwrap_err().to_string(),
            "series `magnitude` has 1 values for 2 times"
        );
        let zero = BodeSeries {
            frequencies_hz: &[0.0, 2.0],
            magnitude_db: &[0.0, 0.0],
            phase_deg: &[0.0, 0.0],
            ..empty
        };
        assert!(bode_svg("x", &zero).is_err());
    }
}
