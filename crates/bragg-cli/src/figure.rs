//! What the SVG figures (`demo`, `compare --plot`) share: the palette and the label format.

use plotters::style::RGBColor;

/// A colour-blind-safe palette (Okabe and Ito, "Color Universal Design", 2008), black
/// last.
pub(crate) const PALETTE: [(u8, u8, u8); 8] = [
    (0, 114, 178),   // blue
    (213, 94, 0),    // vermillion
    (0, 158, 115),   // bluish green
    (204, 121, 167), // reddish purple
    (230, 159, 0),   // orange
    (86, 180, 233),  // sky blue
    (240, 228, 66),  // yellow
    (0, 0, 0),       // black
];

/// The `k`-th colour of [`PALETTE`], cycling.
pub(crate) fn color(k: usize) -> RGBColor {
    let (r, g, b) = PALETTE[k % PALETTE.len()];
    RGBColor(r, g, b)
}

/// A positive value with `digits` significant digits in plain decimal notation
/// (`0.0123`, `1.5`, `120`), the way an axis or a bar is read in mm; below 10⁻⁴ (round-off
/// levels) in scientific notation, which stays short.
pub(crate) fn plain(v: f64, digits: i32) -> String {
    if !v.is_finite() || v <= 0.0 {
        return format!("{v}");
    }
    if v < 1e-4 {
        return format!("{v:.*e}", (digits - 1).max(0) as usize);
    }
    let decimals = (digits - 1 - v.log10().floor() as i32).max(0);
    format!("{v:.*}", decimals as usize)
}

#[cfg(test)]
mod tests {
    use super::plain;

    #[test]
    fn plain_keeps_the_significant_digits_without_exponents() {
        assert_eq!(plain(0.0123456, 2), "0.012");
        assert_eq!(plain(1.0, 1), "1");
        assert_eq!(plain(0.001, 1), "0.001");
        assert_eq!(plain(123.4, 2), "123");
        assert_eq!(plain(9.96, 2), "10.0");
        assert_eq!(plain(0.0, 2), "0");
        assert_eq!(plain(6.93e-13, 2), "6.9e-13");
        assert_eq!(plain(1e-5, 1), "1e-5");
    }
}
