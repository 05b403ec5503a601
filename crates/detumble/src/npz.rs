//! NumPy `.npz` archives of named 1-D float columns: a zip of one `.npy` file per column
//! (format 1.0, little-endian `<f4` or `<f8`), deflate-compressed where that pays (a column of
//! noisy floats saves little and is stored as it is: [`MIN_SAVING`]), with fixed timestamps so that
//! the same columns always give the same bytes. `np.load(path)` reads one as a dict of arrays,
//! `pd.DataFrame(dict(np.load(path)))` as a table. [`read`] reads such archives back (stored or
//! deflated members of 1-D `<f4`/`<f8` arrays) for tests and tools.

use crate::error::Result;
use crate::files::io_error;
use std::path::Path;

/// One column to write, stored at its precision in memory.
#[derive(Clone, Copy, Debug)]
pub enum Column<'a> {
    /// Stored as float64 (`<f8`), exactly.
    F64(&'a [f64]),
    /// Stored as float32 (`<f4`, about 7 significant digits).
    F32(&'a [f32]),
}

impl Column<'_> {
    /// The `.npy` file of the column: header and little-endian data.
    #[cfg(test)]
    fn npy(&self) -> Vec<u8> {
        self.npy_every(1)
    }

    /// The `.npy` file of every `every`-th value of the column (the first included).
    fn npy_every(&self, every: usize) -> Vec<u8> {
        let every = every.max(1);
        let (descr, n, width) = match self {
            Column::F64(v) => ("<f8", v.len().div_ceil(every), 8),
            Column::F32(v) => ("<f4", v.len().div_ceil(every), 4),
        };
        let mut header = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': ({n},), }}");
        // magic (6) + version (2) + header length (2) + header, padded to a multiple of 64, '\n' last
        let total = (10 + header.len() + 1).div_ceil(64) * 64;
        while 10 + header.len() + 1 < total {
            header.push(' ');
        }
        header.push('\n');
        let mut out = Vec::with_capacity(total + n * width);
        out.extend_from_slice(b"\x93NUMPY\x01\x00");
        out.extend_from_slice(&(header.len() as u16).to_le_bytes());
        out.extend_from_slice(header.as_bytes());
        match self {
            Column::F64(v) => v.iter().step_by(every).for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
            Column::F32(v) => v.iter().step_by(every).for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
        }
        out
    }
}

/// DOS date of 1980-01-01 (the zip epoch), time 00:00: fixed so that outputs are reproducible.
const DOS_DATE: u16 = (1 << 5) | 1;

/// The bytes of an `.npz` archive of `columns` (`name` -> member `name.npy`), deflated at
/// `level` (0-10; 0 stores) or an error naming `what` when a member exceeds the zip's 4 GiB.
pub fn to_bytes(columns: &[(&str, Column)], level: u8, what: &Path) -> Result<Vec<u8>> {
    to_bytes_every(columns, 1, level, what)
}

/// [`to_bytes`] of every `every`-th row (the first included), thinned one column at a time
/// (no copy of the whole table).
pub fn to_bytes_every(columns: &[(&str, Column)], every: usize, level: u8, what: &Path) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    let mut central = Vec::new();
    let member = |col: &Column| {
        let npy = col.npy_every(every);
        let (crc, size) = (crc32fast::hash(&npy), npy.len());
        if level == 0 || !worth_deflating(&npy, level) {
            Member { method: 0, crc, size, data: npy }
        } else {
            Member { method: 8, crc, size, data: miniz_oxide::deflate::compress_to_vec(&npy, level) }
        }
    };
    // two members at a time, the second on a scoped thread (deflate is most of the time;
    // at most two columns are held beside the archive)
    for pair in columns.chunks(2) {
        let (first, second) = std::thread::scope(|scope| {
            let second = pair.get(1).map(|(_, col)| scope.spawn(|| member(col)));
            (member(&pair[0].1), second.map(|h| h.join().expect("deflate thread")))
        });
        for ((name, _), m) in pair.iter().zip([Some(first), second].into_iter().flatten()) {
            append_member(&mut out, &mut central, name, &m, what)?;
        }
    }
    finish_archive(out, central, columns.len(), what)
}

/// A member is deflated only if a probe of it shrinks by at least this fraction [-]: the
/// floats of most channels are noise in their last bits and save 5 to 15 %, for most of the
/// time an archive takes to write (measured on a 900 s run: storing the members that save
/// under 15 % makes the archive 6 % larger and halves the deflating).
pub const MIN_SAVING: f64 = 0.15;

/// Bytes of each of a probe's three slices (start, middle, end of the member) [bytes].
const PROBE: usize = 4096;

/// Whether deflating `npy` at `level` saves at least [`MIN_SAVING`] of a probe of its start,
/// middle and end (a member of up to four probes' size is always deflated).
fn worth_deflating(npy: &[u8], level: u8) -> bool {
    let n = npy.len();
    if n <= 4 * PROBE {
        return true;
    }
    let mid = n / 2;
    let probe = [&npy[..PROBE], &npy[mid..mid + PROBE], &npy[n - PROBE..]].concat();
    let packed = miniz_oxide::deflate::compress_to_vec(&probe, level);
    (packed.len() as f64) <= (1.0 - MIN_SAVING) * probe.len() as f64
}

/// One archive member before its headers.
struct Member {
    /// Zip compression method (0 stored, 8 deflated).
    method: u16,
    /// CRC-32 of the uncompressed bytes.
    crc: u32,
    /// Uncompressed size [bytes].
    size: usize,
    /// The bytes as stored.
    data: Vec<u8>,
}

/// Appends member `name.npy` (local header and data to `out`, its directory entry to
/// `central`); `what` names the archive in errors.
fn append_member(out: &mut Vec<u8>, central: &mut Vec<u8>, name: &str, m: &Member, what: &Path) -> Result<()> {
    let too_big = || io_error(what, "a column is over 4 GiB (zip64 is not written)");
    let Member { method, crc, .. } = *m;
    let file = format!("{name}.npy");
    let offset = u32::try_from(out.len()).map_err(|_| too_big())?;
    let csize = u32::try_from(m.data.len()).map_err(|_| too_big())?;
    let usize_ = u32::try_from(m.size).map_err(|_| too_big())?;
    // local file header
    out.extend_from_slice(&0x0403_4b50u32.to_le_bytes());
    for v in [20u16, 0, method, 0, DOS_DATE] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    for v in [crc, csize, usize_] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.extend_from_slice(&(file.len() as u16).to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes());
    out.extend_from_slice(file.as_bytes());
    out.extend_from_slice(&m.data);
    // its central directory entry
    central.extend_from_slice(&0x0201_4b50u32.to_le_bytes());
    for v in [20u16, 20, 0, method, 0, DOS_DATE] {
        central.extend_from_slice(&v.to_le_bytes());
    }
    for v in [crc, csize, usize_] {
        central.extend_from_slice(&v.to_le_bytes());
    }
    for v in [file.len() as u16, 0, 0, 0, 0] {
        central.extend_from_slice(&v.to_le_bytes());
    }
    central.extend_from_slice(&0u32.to_le_bytes());
    central.extend_from_slice(&offset.to_le_bytes());
    central.extend_from_slice(file.as_bytes());
    Ok(())
}

/// Appends the central directory and its end record to the members in `out`.
fn finish_archive(mut out: Vec<u8>, central: Vec<u8>, n_columns: usize, what: &Path) -> Result<Vec<u8>> {
    let too_big = || io_error(what, "a column is over 4 GiB (zip64 is not written)");
    let n = u16::try_from(n_columns).map_err(|_| io_error(what, "over 65535 columns"))?;
    let cd_offset = u32::try_from(out.len()).map_err(|_| too_big())?;
    let cd_size = central.len() as u32;
    out.extend_from_slice(&central);
    out.extend_from_slice(&0x0605_4b50u32.to_le_bytes());
    for v in [0u16, 0, n, n] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.extend_from_slice(&cd_size.to_le_bytes());
    out.extend_from_slice(&cd_offset.to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes());
    Ok(out)
}

fn u16_at(b: &[u8], at: usize) -> Option<u16> {
    Some(u16::from_le_bytes(b.get(at..at + 2)?.try_into().ok()?))
}

fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_le_bytes(b.get(at..at + 4)?.try_into().ok()?))
}

/// Reads an `.npz` archive of 1-D `<f4`/`<f8` arrays: `(name, values as f64)` in archive order;
/// a malformed archive is an [`Error::Io`](crate::Error::Io) naming `path` and what is wrong.
pub fn read(path: &Path) -> Result<Vec<(String, Vec<f64>)>> {
    let bytes = std::fs::read(path).map_err(|e| io_error(path, e))?;
    parse(&bytes).map_err(|reason| io_error(path, reason))
}

/// [`read`] on the archive's bytes; the error says what is wrong.
pub fn parse(b: &[u8]) -> std::result::Result<Vec<(String, Vec<f64>)>, String> {
    let bad = |what: &str| format!("not a readable .npz archive: {what}");
    // the end-of-central-directory record (a comment of up to 64 KiB may follow it)
    let eocd = (0..b.len().saturating_sub(21))
        .rev()
        .take(65536 + 22)
        .find(|&i| u32_at(b, i) == Some(0x0605_4b50))
        .ok_or_else(|| bad("no end of central directory"))?;
    let n = u16_at(b, eocd + 10).ok_or_else(|| bad("truncated"))? as usize;
    let mut at = u32_at(b, eocd + 16).ok_or_else(|| bad("truncated"))? as usize;
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        if u32_at(b, at) != Some(0x0201_4b50) {
            return Err(bad("bad central directory entry"));
        }
        let field = |o: usize| u16_at(b, at + o).map(usize::from).ok_or_else(|| bad("truncated"));
        let method = field(10)?;
        let csize = u32_at(b, at + 20).ok_or_else(|| bad("truncated"))? as usize;
        let (name_len, extra_len, comment_len) = (field(28)?, field(30)?, field(32)?);
        let local = u32_at(b, at + 42).ok_or_else(|| bad("truncated"))? as usize;
        let name = b.get(at + 46..at + 46 + name_len).ok_or_else(|| bad("truncated"))?;
        let name = String::from_utf8_lossy(name).into_owned();
        at += 46 + name_len + extra_len + comment_len;
        if u32_at(b, local) != Some(0x0403_4b50) {
            return Err(bad("bad local header"));
        }
        let start =
            local + 30 + u16_at(b, local + 26).unwrap_or(0) as usize + u16_at(b, local + 28).unwrap_or(0) as usize;
        let data = b.get(start..start + csize).ok_or_else(|| bad("truncated member"))?;
        let npy = match method {
            0 => data.to_vec(),
            8 => miniz_oxide::inflate::decompress_to_vec(data).map_err(|e| bad(&format!("{name}: {e:?}")))?,
            m => return Err(bad(&format!("{name}: compression method {m}"))),
        };
        let key = name.strip_suffix(".npy").unwrap_or(&name).to_string();
        out.push((key, parse_npy(&npy).map_err(|e| bad(&format!("{name}: {e}")))?));
    }
    Ok(out)
}

/// The values of a 1-D little-endian `<f4`/`<f8` `.npy` file.
fn parse_npy(b: &[u8]) -> std::result::Result<Vec<f64>, String> {
    if !b.starts_with(b"\x93NUMPY") {
        return Err("no .npy magic".into());
    }
    let (len, start) = match b.get(6) {
        Some(1) => (u16_at(b, 8).ok_or("truncated")? as usize, 10),
        Some(2 | 3) => (u32_at(b, 8).ok_or("truncated")? as usize, 12),
        _ => return Err("unknown .npy version".into()),
    };
    let header =
        std::str::from_utf8(b.get(start..start + len).ok_or("truncated header")?).map_err(|e| e.to_string())?;
    let data = &b[start + len..];
    if header.contains("'fortran_order': True") {
        return Err("Fortran order".into());
    }
    let shape = header.split("'shape':").nth(1).and_then(|s| s.split(')').next()).ok_or("no shape")?;
    let dims: Vec<&str> =
        shape.trim().trim_start_matches('(').split(',').map(str::trim).filter(|s| !s.is_empty()).collect();
    let n: usize = match dims.as_slice() {
        [d] => d.parse().map_err(|_| "bad shape")?,
        _ => return Err(format!("shape ({shape}) is not 1-D")),
    };
    let values: Vec<f64> = if header.contains("'<f8'") {
        data.chunks_exact(8).take(n).map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8]))).collect()
    } else if header.contains("'<f4'") {
        data.chunks_exact(4).take(n).map(|c| f32::from_le_bytes(c.try_into().unwrap_or([0; 4])) as f64).collect()
    } else {
        return Err("dtype is neither <f4 nor <f8".into());
    };
    if values.len() != n {
        return Err(format!("{} values for shape ({n},)", values.len()));
    }
    Ok(values)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_round_trip_exactly_in_f64_and_f32() {
        let a: Vec<f64> = (0..1000).map(|k| (k as f64 * 0.37).sin() * 1e3 + 1.0 / 3.0).collect();
        let b: Vec<f64> = (0..1000).map(|k| k as f64 * 0.01).collect();
        let b32: Vec<f32> = b.iter().map(|&x| x as f32).collect();
        for level in [0, 6] {
            let bytes =
                to_bytes(&[("a", Column::F64(&a)), ("b_f32", Column::F32(&b32))], level, Path::new("x")).unwrap();
            let back = parse(&bytes).unwrap();
            assert_eq!(back[0].0, "a");
            assert_eq!(back[1].0, "b_f32");
            assert_eq!(back[0].1, a, "f64 is exact");
            // f32 storage is the nearest f32 (round to nearest), nothing else
            for (x, y) in back[1].1.iter().zip(&b) {
                assert_eq!(*x, *y as f32 as f64);
            }
        }
        // thinned: the first row and every 3rd after it (1000 rows -> 334)
        let bytes = to_bytes_every(&[("a", Column::F64(&a))], 3, 1, Path::new("x")).unwrap();
        let back = parse(&bytes).unwrap();
        assert_eq!(back[0].1, a.iter().step_by(3).copied().collect::<Vec<_>>());
        assert_eq!(back[0].1.len(), 334);
    }

    #[test]
    fn noise_is_stored_and_smooth_columns_are_deflated() {
        // 20,000 f32 of a hashed sequence (random sign, mantissa and one of 64 exponents: noise
        // in 30 of 32 bits) and of a slow ramp
        let noise: Vec<f32> = (0..20_000u64)
            .map(|k| {
                let h = (k.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 16) as u32;
                let exponent = 100 + ((k.wrapping_mul(0xD6E8_FEB8_6659_FD93) >> 58) as u32);
                f32::from_bits((h & 0x807f_ffff) | (exponent << 23))
            })
            .collect();
        let ramp: Vec<f32> = (0..20_000).map(|k| (k / 100) as f32).collect();
        let cols = [("noise", Column::F32(&noise)), ("ramp", Column::F32(&ramp))];
        let bytes = to_bytes(&cols, 1, Path::new("x")).unwrap();
        // zip local headers: method at offset 8 of each (0 stored, 8 deflated)
        let methods: Vec<u16> = (0..bytes.len() - 4)
            .filter(|&i| bytes[i..i + 4] == 0x0403_4b50u32.to_le_bytes())
            .map(|i| u16::from_le_bytes([bytes[i + 8], bytes[i + 9]]))
            .collect();
        assert_eq!(methods, [0, 8], "noise stored, the ramp deflated");
        let back = parse(&bytes).unwrap();
        assert!(back[0].1.iter().zip(&noise).all(|(x, y)| *x == f64::from(*y)));
        assert!(back[1].1.iter().zip(&ramp).all(|(x, y)| *x == f64::from(*y)));
    }

    #[test]
    fn npy_headers_are_aligned_and_truncation_is_an_error() {
        let v = [1.0, 2.0];
        let npy = Column::F32(&[1.0f32, 2.0]).npy();
        let hlen = u16::from_le_bytes([npy[8], npy[9]]) as usize;
        assert_eq!((10 + hlen) % 64, 0, "numpy aligns the data to 64 bytes");
        assert_eq!(npy[10 + hlen - 1], b'\n');
        let bytes = to_bytes(&[("v", Column::F64(&v))], 6, Path::new("x")).unwrap();
        assert!(parse(&bytes[..bytes.len() / 2]).is_err());
        assert!(parse(b"not a zip").is_err());
    }
}
