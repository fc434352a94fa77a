//! NumPy `.npy` (format 1.0) writer for float32 arrays, so the grid opens with `numpy.load`.

use std::io::{self, Write};
use std::path::Path;

/// The file's bytes: magic, version, a header dict padded to a multiple of 64, the data.
pub fn npy_bytes(shape: &[usize], data: &[f32]) -> Vec<u8> {
    let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    let shape_text = if dims.len() == 1 {
        format!("({},)", dims[0])
    } else {
        format!("({})", dims.join(", "))
    };
    let mut header = format!("{{'descr': '<f4', 'fortran_order': False, 'shape': {shape_text}, }}");
    let unpadded = 10 + header.len() + 1;
    header.push_str(&" ".repeat((64 - unpadded % 64) % 64));
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + 4 * data.len());
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    for v in data {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

/// Writes an `.npy` file atomically.
pub fn write_npy(path: &Path, shape: &[usize], data: &[f32]) -> io::Result<()> {
    debug_assert_eq!(shape.iter().product::<usize>(), data.len());
    scenes::atomic::write_with(path, |w: &mut dyn Write| {
        w.write_all(&npy_bytes(shape, data))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_is_aligned_and_describes_the_array() {
        let b = npy_bytes(&[2, 3, 4], &[1.5; 24]);
        let hlen = u16::from_le_bytes([b[8], b[9]]) as usize;
        assert_eq!((10 + hlen) % 64, 0);
        let h = std::str::from_utf8(&b[10..10 + hlen]).unwrap();
        assert!(h.contains("'shape': (2, 3, 4)") && h.ends_with('\n'));
        assert_eq!(b.len(), 10 + hlen + 96);
        assert_eq!(
            f32::from_le_bytes(b[10 + hlen..14 + hlen].try_into().unwrap()),
            1.5
        );
    }
}
