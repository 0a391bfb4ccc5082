//! JSON output with every number a plain decimal (docs/formats/README.md): no exponent notation.

use serde::Serialize;
use std::io;

/// A serde_json formatter that writes floats in plain decimal notation (`0.00000000012`, `8.0`),
/// using Rust's shortest round-trip digits, and non-finite floats as `null`.
#[derive(Debug, Clone, Copy, Default)]
pub struct PlainDecimals;

impl serde_json::ser::Formatter for PlainDecimals {
    fn write_f64<W: ?Sized + io::Write>(&mut self, writer: &mut W, value: f64) -> io::Result<()> {
        if !value.is_finite() {
            return writer.write_all(b"null");
        }
        let text = value.to_string();
        writer.write_all(text.as_bytes())?;
        if !text.contains('.') {
            writer.write_all(b".0")?;
        }
        Ok(())
    }

    fn write_f32<W: ?Sized + io::Write>(&mut self, writer: &mut W, value: f32) -> io::Result<()> {
        self.write_f64(writer, f64::from(value))
    }
}

/// `value` as compact JSON with plain decimals.
pub fn to_vec<T: Serialize + ?Sized>(value: &T) -> Vec<u8> {
    let mut out = Vec::new();
    let mut ser = serde_json::Serializer::with_formatter(&mut out, PlainDecimals);
    value.serialize(&mut ser).expect("serialising to memory cannot fail");
    out
}

/// `value` as compact JSON text with plain decimals.
pub fn to_string<T: Serialize + ?Sized>(value: &T) -> String {
    String::from_utf8(to_vec(value)).expect("serde_json writes UTF-8")
}

#[cfg(test)]
mod tests {
    #[test]
    fn floats_are_written_without_exponents() {
        let text = super::to_string(&[8.0, 1.5e-11, 1e21, -0.25, f64::NAN]);
        assert_eq!(text, "[8.0,0.000000000015,1000000000000000000000.0,-0.25,null]");
        let back: Vec<Option<f64>> = serde_json::from_str(&text).unwrap();
        assert_eq!(back[1], Some(1.5e-11));
    }
}

/// A lattice coordinate as text without the binary noise of `i · step` (`0.0295`, not
/// `0.029500000000000002`): rounded to 1e-12, far below any lattice step.
pub fn coordinate(v: f64) -> String {
    let r = (v * 1e12).round() / 1e12;
    // -0 prints as "-0"; a coordinate of zero has no sign.
    if r == 0.0 { "0".to_string() } else { r.to_string() }
}

#[cfg(test)]
mod coordinate_tests {
    #[test]
    fn lattice_coordinates_print_without_binary_noise() {
        assert_eq!(super::coordinate(59.0 * 0.0005), "0.0295");
        assert_eq!(super::coordinate(-9.0 * 0.002), "-0.018");
        assert_eq!(super::coordinate(-0.0), "0");
    }
}
