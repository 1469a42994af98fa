//! Reading and writing NumPy `.npy` arrays (format versions 1.0, 2.0, 3.0).
//!
//! Reading accepts float32 and float64 (and uint32), little- or big-endian,
//! C or Fortran order, and returns the data in C order. Nothing is allocated
//! from the header's claims before they are checked against the bytes that
//! are really there. Writing produces version 1.0 (2.0 for huge headers),
//! little-endian, C order, with the header padded to 64 bytes as NumPy does.
//!
//! ```
//! use orient::npy;
//! let mut bytes = Vec::new();
//! npy::write(&mut bytes, &[2, 3], &[1.0f32, 2.0, 3.0, 4.0, 5.0, 6.0])?;
//! let a = npy::parse(&bytes, "example.npy")?;
//! assert_eq!(a.shape, vec![2, 3]);
//! assert_eq!(a.data.to_f64()[5], 6.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::io::Write;

/// The magic string every `.npy` file starts with.
pub const MAGIC: &[u8; 6] = b"\x93NUMPY";

/// Why a `.npy` file could not be read. Each message names the source.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum NpyError {
    /// Reading the file failed.
    #[error("{source_name}: cannot read: {error}")]
    Io {
        /// The file (or `-` for stdin).
        source_name: String,
        /// The underlying error.
        error: std::io::Error,
    },
    /// The file does not start with NumPy's magic string.
    #[error("{0}: not a .npy file (bad magic; expected \\x93NUMPY)")]
    BadMagic(String),
    /// A format version other than 1.0, 2.0 or 3.0.
    #[error(
        "{source_name}: unsupported .npy format version {major}.{minor} (supported: 1.0, 2.0, 3.0)"
    )]
    UnsupportedVersion {
        /// The file.
        source_name: String,
        /// Major version byte.
        major: u8,
        /// Minor version byte.
        minor: u8,
    },
    /// The header is not the dictionary NumPy writes.
    #[error("{source_name}: bad .npy header: {reason}")]
    BadHeader {
        /// The file.
        source_name: String,
        /// What is wrong.
        reason: String,
    },
    /// A dtype orient does not read.
    #[error("{source_name}: unsupported dtype {descr:?} (supported: float32 and float64, in either byte order: '<f4', '>f4', '<f8', '>f8')")]
    UnsupportedDtype {
        /// The file.
        source_name: String,
        /// The `descr` found.
        descr: String,
    },
    /// Fewer data bytes than the header's shape needs.
    #[error("{source_name}: data is shorter than the header says: shape {} needs {expected} bytes, found {found}", shape_text(.shape))]
    Truncated {
        /// The file.
        source_name: String,
        /// The shape in the header.
        shape: Vec<usize>,
        /// Bytes needed.
        expected: u64,
        /// Bytes present.
        found: u64,
    },
}

/// The element types orient reads and writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dtype {
    /// float32.
    F32,
    /// float64.
    F64,
    /// uint32 (status arrays).
    U32,
}

impl Dtype {
    /// Bytes per element.
    pub fn size(self) -> usize {
        match self {
            Dtype::F32 | Dtype::U32 => 4,
            Dtype::F64 => 8,
        }
    }

    fn descr(self) -> &'static str {
        match self {
            Dtype::F32 => "<f4",
            Dtype::F64 => "<f8",
            Dtype::U32 => "<u4",
        }
    }
}

/// Array data in C order, in the file's precision.
#[derive(Debug, Clone, PartialEq)]
pub enum Data {
    /// float32 values.
    F32(Vec<f32>),
    /// float64 values.
    F64(Vec<f64>),
    /// uint32 values.
    U32(Vec<u32>),
}

impl Data {
    /// The dtype of the data.
    pub fn dtype(&self) -> Dtype {
        match self {
            Data::F32(_) => Dtype::F32,
            Data::F64(_) => Dtype::F64,
            Data::U32(_) => Dtype::U32,
        }
    }

    /// Number of scalars.
    pub fn len(&self) -> usize {
        match self {
            Data::F32(v) => v.len(),
            Data::F64(v) => v.len(),
            Data::U32(v) => v.len(),
        }
    }

    /// Whether there are no scalars.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The values widened to f64 (exact for f32 and u32).
    pub fn to_f64(&self) -> Vec<f64> {
        match self {
            Data::F32(v) => v.iter().map(|&x| f64::from(x)).collect(),
            Data::F64(v) => v.clone(),
            Data::U32(v) => v.iter().map(|&x| f64::from(x)).collect(),
        }
    }
}

/// A parsed `.npy` array.
#[derive(Debug, Clone, PartialEq)]
pub struct Array {
    /// The shape (empty for a 0-d array).
    pub shape: Vec<usize>,
    /// The values, C order.
    pub data: Data,
}

/// Reads and parses the `.npy` file at `path` (`-` reads stdin, as any
/// [stream](is_stream), by [`read_stream`]).
/// A file's header is checked against its size before any data is read.
pub fn read_path(path: &str) -> Result<Array, NpyError> {
    let io = |error| NpyError::Io {
        source_name: path.to_string(),
        error,
    };
    if !is_stream(path) {
        return NpyFile::open(path)?.read_all();
    }
    if path == "-" {
        read_stream(&mut stdin_unbuffered().map_err(io)?, path)
    } else {
        read_stream(&mut std::fs::File::open(path).map_err(io)?, path)
    }
}

/// Stdin read without a buffer of its own, so that nothing past what is
/// asked for is taken from it (std's `stdin()` reads ahead 8 KiB).
#[cfg(unix)]
fn stdin_unbuffered() -> std::io::Result<std::fs::File> {
    use std::os::fd::AsFd;
    Ok(std::fs::File::from(
        std::io::stdin().as_fd().try_clone_to_owned()?,
    ))
}

/// Stdin (buffered where there is no file descriptor to read it by).
#[cfg(not(unix))]
fn stdin_unbuffered() -> std::io::Result<std::io::Stdin> {
    Ok(std::io::stdin())
}

/// Reads one array from a stream, in order: the magic and the header
/// first, then exactly the bytes its shape needs, reserved at once. So a
/// stream that is not an array (or never ends, as `/dev/zero`) fails at
/// its first bytes, a header whose data cannot be held is an
/// out-of-memory error before any data is read, and bytes after the array
/// are left unread (as `np.load` leaves them).
pub fn read_stream(r: &mut impl std::io::Read, name: &str) -> Result<Array, NpyError> {
    use std::io::Read;
    let io = |error| NpyError::Io {
        source_name: name.to_string(),
        error,
    };
    // Reads on until `bytes` holds `upto` bytes or the stream ends.
    let mut fill = |bytes: &mut Vec<u8>, upto: usize| -> Result<(), NpyError> {
        if let Some(more) = upto.checked_sub(bytes.len()) {
            r.by_ref()
                .take(more as u64)
                .read_to_end(bytes)
                .map_err(io)?;
        }
        Ok(())
    };
    // The magic, the version and the header's length: 10 or 12 bytes.
    let mut bytes = Vec::new();
    fill(&mut bytes, 12)?;
    let (_, end) = header_span(&bytes, u64::MAX, name)?;
    fill(&mut bytes, end)?;
    // Again against what the stream held: a header cut short is the
    // error a file's is.
    let (start, end) = header_span(&bytes, bytes.len() as u64, name)?;
    let l = layout(&bytes[start..end], end, u64::MAX, name)?;
    // `layout` checked that the data's bytes fit the address space.
    let need = l.count() * l.dtype.size();
    let total = end.checked_add(need).ok_or_else(|| NpyError::BadHeader {
        source_name: name.to_string(),
        reason: "shape overflows: its bytes exceed the address space".to_string(),
    })?;
    bytes
        .try_reserve_exact(total.saturating_sub(bytes.len()))
        .map_err(|_| {
            io(std::io::Error::new(
                std::io::ErrorKind::OutOfMemory,
                format!("out of memory: the header's data ({need} bytes) does not fit"),
            ))
        })?;
    fill(&mut bytes, total)?;
    if bytes.len() < total {
        return Err(NpyError::Truncated {
            source_name: name.to_string(),
            shape: l.shape,
            expected: need as u64,
            found: (bytes.len() - end) as u64,
        });
    }
    parse(&bytes, name)
}

/// Whether `path` is read as a stream, whole, in order and once: `-`
/// (stdin) or a file that is not a regular one (a pipe, `/dev/stdin`,
/// a shell's process substitution), which has no size to check a header
/// against and cannot be read at offsets.
pub fn is_stream(path: &str) -> bool {
    path == "-" || std::fs::metadata(path).is_ok_and(|m| !m.is_file() && !m.is_dir())
}

/// Where an array's values lie in its file, from the header: everything
/// [`NpyFile::read_rows`] needs to read any part of it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Layout {
    /// The shape (empty for a 0-d array).
    pub shape: Vec<usize>,
    /// The element type.
    pub dtype: Dtype,
    /// Whether the values are big-endian.
    pub big_endian: bool,
    /// Whether the values are in Fortran order (first axis fastest).
    pub fortran: bool,
    /// Byte offset of the first value.
    pub data_offset: u64,
}

impl Layout {
    /// Number of scalars (the product of the shape; 1 for 0-d).
    pub fn count(&self) -> usize {
        self.shape.iter().product()
    }
}

/// The longest header read (1 MiB).
const MAX_HEADER: usize = 1 << 20;

/// Checks the magic and version and returns the header's byte range.
/// `prefix` is the start of the file (at least 12 bytes when there are),
/// `total` the file's length.
fn header_span(prefix: &[u8], total: u64, name: &str) -> Result<(usize, usize), NpyError> {
    let bad = |reason: &str| NpyError::BadHeader {
        source_name: name.to_string(),
        reason: reason.to_string(),
    };
    if prefix.len() < 8 {
        // The magic's start and no more: a .npy file cut short.
        let cut = !prefix.is_empty() && MAGIC.starts_with(&prefix[..prefix.len().min(6)]);
        return Err(if cut {
            bad("file ends inside the header")
        } else {
            NpyError::BadMagic(name.to_string())
        });
    }
    if &prefix[..6] != MAGIC {
        return Err(NpyError::BadMagic(name.to_string()));
    }
    let (major, minor) = (prefix[6], prefix[7]);
    let (header_len, start): (usize, usize) = match major {
        1 if prefix.len() >= 10 => (usize::from(u16::from_le_bytes([prefix[8], prefix[9]])), 10),
        2 | 3 if prefix.len() >= 12 => (
            u32::from_le_bytes([prefix[8], prefix[9], prefix[10], prefix[11]]) as usize,
            12,
        ),
        1..=3 => return Err(bad("file ends inside the header")),
        _ => {
            return Err(NpyError::UnsupportedVersion {
                source_name: name.to_string(),
                major,
                minor,
            })
        }
    };
    if minor != 0 {
        return Err(NpyError::UnsupportedVersion {
            source_name: name.to_string(),
            major,
            minor,
        });
    }
    // numpy writes headers of about a hundred bytes and by default refuses
    // those over 10,000; a longer one is not an array's (and a stream's
    // would be read whole before it could be parsed).
    if header_len > MAX_HEADER {
        return Err(bad(&format!(
            "header length {header_len} exceeds {MAX_HEADER} bytes"
        )));
    }
    let end = start
        .checked_add(header_len)
        .filter(|&e| e as u64 <= total)
        .ok_or_else(|| bad("header length runs past the end of the file"))?;
    Ok((start, end))
}

/// The dtype and byte order (big-endian: true) of a header's `descr`, in
/// these spellings of the three, all of which numpy reads too: a byte
/// order (`<`, `>`, or `=` or `|` or none for this machine's) and
/// `f4`/`f`, `f8`/`d` or `u4`, or the names `float32`, `float64` and
/// `uint32`.
fn dtype_of(descr: &str) -> Option<(Dtype, bool)> {
    let native_big = cfg!(target_endian = "big");
    let named = match descr {
        "float32" => Some(Dtype::F32),
        "float64" => Some(Dtype::F64),
        "uint32" => Some(Dtype::U32),
        _ => None,
    };
    if let Some(d) = named {
        return Some((d, native_big));
    }
    let (big, code) = match descr.as_bytes().first()? {
        b'<' => (false, &descr[1..]),
        b'>' => (true, &descr[1..]),
        b'=' | b'|' => (native_big, &descr[1..]),
        _ => (native_big, descr),
    };
    let dtype = match code {
        "f4" | "f" => Dtype::F32,
        "f8" | "d" => Dtype::F64,
        "u4" => Dtype::U32,
        _ => return None,
    };
    Some((dtype, big))
}

/// Parses the header text (the bytes of `header_span`) into a layout and
/// checks that the file (`total` bytes) holds all the data it claims.
fn layout(text: &[u8], end: usize, total: u64, name: &str) -> Result<Layout, NpyError> {
    let bad = |reason: &str| NpyError::BadHeader {
        source_name: name.to_string(),
        reason: reason.to_string(),
    };
    let text = std::str::from_utf8(text).map_err(|_| bad("header is not text"))?;
    let header = parse_header(text).map_err(|r| bad(&r))?;
    let Some((dtype, big)) = dtype_of(&header.descr) else {
        return Err(NpyError::UnsupportedDtype {
            source_name: name.to_string(),
            descr: header.descr,
        });
    };
    let count = header
        .shape
        .iter()
        .try_fold(1usize, |a, &d| a.checked_mul(d))
        .filter(|c| {
            c.checked_mul(dtype.size())
                .is_some_and(|b| b <= isize::MAX as usize)
        })
        .ok_or_else(|| bad("shape overflows: its bytes exceed the address space"))?;
    let need = (count as u128) * dtype.size() as u128;
    let have = u128::from(total.saturating_sub(end as u64));
    if need > have {
        return Err(NpyError::Truncated {
            source_name: name.to_string(),
            shape: header.shape,
            expected: need.min(u64::MAX as u128) as u64,
            found: have as u64,
        });
    }
    Ok(Layout {
        shape: header.shape,
        dtype,
        big_endian: big,
        fortran: header.fortran,
        data_offset: end as u64,
    })
}

/// Parses a whole `.npy` file held in memory; `name` appears in errors.
pub fn parse(bytes: &[u8], name: &str) -> Result<Array, NpyError> {
    let total = bytes.len() as u64;
    let (start, end) = header_span(bytes, total, name)?;
    let l = layout(&bytes[start..end], end, total, name)?;
    let count = l.count();
    let raw = &bytes[end..end + count * l.dtype.size()];
    let order = |n| c_order_index(&l.shape, l.fortran, n);
    // The common case, the host's byte order and C order: one copy of the
    // bytes (alignment-safe).
    let swap = l.big_endian != cfg!(target_endian = "big");
    let plain = !swap && (!l.fortran || l.shape.len() < 2);
    let data = match l.dtype {
        Dtype::F32 if plain => Data::F32(copy_plain(raw)),
        Dtype::F64 if plain => Data::F64(copy_plain(raw)),
        Dtype::U32 if plain => Data::U32(copy_plain(raw)),
        Dtype::F32 => Data::F32(decode(raw, count, order, swap)),
        Dtype::F64 => Data::F64(decode(raw, count, order, swap)),
        Dtype::U32 => Data::U32(decode(raw, count, order, swap)),
    };
    Ok(Array {
        shape: l.shape,
        data,
    })
}

/// An open `.npy` file whose header has been checked against its size:
/// any range of rows (along the first axis) can be read with positioned
/// reads, so arrays larger than memory are read a piece at a time.
/// (Memory-mapping would need `unsafe`, which orient keeps in `src/vk`.)
#[derive(Debug)]
pub struct NpyFile {
    file: std::fs::File,
    name: String,
    layout: Layout,
}

impl NpyFile {
    /// Opens `path` and checks its header (magic, version, dtype, shape
    /// against the file size) without reading the data.
    pub fn open(path: &str) -> Result<NpyFile, NpyError> {
        let io = |error| NpyError::Io {
            source_name: path.to_string(),
            error,
        };
        let file = std::fs::File::open(path).map_err(io)?;
        let meta = file.metadata().map_err(io)?;
        if meta.is_dir() {
            return Err(io(std::io::Error::other("is a directory")));
        }
        let total = meta.len();
        let mut prefix = vec![0u8; total.min(12) as usize];
        read_at(&file, &mut prefix, 0).map_err(io)?;
        let (start, end) = header_span(&prefix, total, path)?;
        let mut text = vec![0u8; end - start];
        read_at(&file, &mut text, start as u64).map_err(io)?;
        let layout = layout(&text, end, total, path)?;
        Ok(NpyFile {
            file,
            name: path.to_string(),
            layout,
        })
    }

    /// The header's layout.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// Rows along the first axis (1 for a 0-d array).
    pub fn rows(&self) -> usize {
        self.layout.shape.first().copied().unwrap_or(1)
    }

    /// Scalars per row (the product of the shape after the first axis).
    pub fn row_width(&self) -> usize {
        self.layout.shape.iter().skip(1).product()
    }

    /// Reads the whole array.
    pub fn read_all(&self) -> Result<Array, NpyError> {
        Ok(Array {
            shape: self.layout.shape.clone(),
            data: self.read_rows(0, self.rows())?,
        })
    }

    /// Reads rows `start..start + count` in C order, native byte order.
    /// Fortran-order files are read one column range at a time.
    pub fn read_rows(&self, start: usize, count: usize) -> Result<Data, NpyError> {
        self.read_rows_into(start, count, None)
    }

    /// [`NpyFile::read_rows`] into the memory of `reuse` when it holds the
    /// file's dtype (a streamed reader hands back each chunk's buffer, so
    /// the next chunk lands in pages that are already mapped).
    pub fn read_rows_into(
        &self,
        start: usize,
        count: usize,
        reuse: Option<Data>,
    ) -> Result<Data, NpyError> {
        let rows = self.rows();
        if start.checked_add(count).is_none_or(|e| e > rows) {
            return Err(NpyError::BadHeader {
                source_name: self.name.clone(),
                reason: format!(
                    "rows {start}..{} asked of {rows}",
                    start.saturating_add(count)
                ),
            });
        }
        Ok(match self.layout.dtype {
            Dtype::F32 => Data::F32(self.read_typed(
                start,
                count,
                match reuse {
                    Some(Data::F32(v)) => v,
                    _ => Vec::new(),
                },
            )?),
            Dtype::F64 => Data::F64(self.read_typed(
                start,
                count,
                match reuse {
                    Some(Data::F64(v)) => v,
                    _ => Vec::new(),
                },
            )?),
            Dtype::U32 => Data::U32(self.read_typed(
                start,
                count,
                match reuse {
                    Some(Data::U32(v)) => v,
                    _ => Vec::new(),
                },
            )?),
        })
    }

    fn read_typed<T: bytemuck::Pod + Default>(
        &self,
        start: usize,
        count: usize,
        mut out: Vec<T>,
    ) -> Result<Vec<T>, NpyError> {
        let size = std::mem::size_of::<T>();
        let io = |error| NpyError::Io {
            source_name: self.name.clone(),
            error,
        };
        let l = &self.layout;
        let w = self.row_width();
        // Only a file in the other byte order needs its values swapped.
        let swap = l.big_endian != cfg!(target_endian = "big");
        let fix = |v: &mut [T]| {
            if swap {
                v.iter_mut().for_each(|x| *x = swapped(*x));
            }
        };
        // Every value is overwritten: keep the old ones, only add.
        out.truncate(count * w);
        out.try_reserve_exact(count * w - out.len()).map_err(|_| {
            io(std::io::Error::new(
                std::io::ErrorKind::OutOfMemory,
                format!(
                    "out of memory: {} values of {size} bytes do not fit",
                    count * w
                ),
            ))
        })?;
        out.resize(count * w, T::default());
        if !l.fortran || l.shape.len() < 2 {
            let off = l.data_offset + (start * w * size) as u64;
            read_at(&self.file, bytemuck::cast_slice_mut(&mut out), off).map_err(io)?;
            fix(&mut out);
            return Ok(out);
        }
        // Fortran order: column p (trailing indices, first fastest) holds
        // all rows contiguously.
        let rows = self.rows();
        let trailing = &l.shape[1..];
        let mut column = vec![T::default(); count];
        for p in 0..w {
            let off = l.data_offset + ((p * rows + start) * size) as u64;
            read_at(&self.file, bytemuck::cast_slice_mut(&mut column), off).map_err(io)?;
            fix(&mut column);
            // C-order position of column p within a row.
            let (mut rem, mut c, mut stride) = (p, 0, 1);
            let mut strides = vec![0usize; trailing.len()];
            for ax in (0..trailing.len()).rev() {
                strides[ax] = stride;
                stride *= trailing[ax];
            }
            for (ax, &d) in trailing.iter().enumerate() {
                c += (rem % d.max(1)) * strides[ax];
                rem /= d.max(1);
            }
            for (r, &x) in column.iter().enumerate() {
                out[r * w + c] = x;
            }
        }
        Ok(out)
    }
}

/// Fills `buf` from `file` at `offset` (a positioned read on Unix).
#[cfg(unix)]
fn read_at(file: &std::fs::File, buf: &mut [u8], offset: u64) -> std::io::Result<()> {
    use std::os::unix::fs::FileExt;
    file.read_exact_at(buf, offset)
}

/// Fills `buf` from `file` at `offset` (seek and read elsewhere).
#[cfg(not(unix))]
fn read_at(file: &std::fs::File, buf: &mut [u8], offset: u64) -> std::io::Result<()> {
    use std::io::{Read, Seek, SeekFrom};
    let mut f = file;
    f.seek(SeekFrom::Start(offset))?;
    f.read_exact(buf)
}

/// The values of little-endian bytes on a little-endian host, by one copy.
fn copy_plain<T: bytemuck::Pod>(raw: &[u8]) -> Vec<T> {
    let mut v = vec![T::zeroed(); raw.len() / std::mem::size_of::<T>()];
    bytemuck::cast_slice_mut::<T, u8>(&mut v).copy_from_slice(raw);
    v
}

/// Decodes `count` elements; `order(c)` gives the file position of the
/// element at C-order index `c`.
fn decode<T: bytemuck::Pod>(
    raw: &[u8],
    count: usize,
    order: impl Fn(usize) -> usize,
    swap: bool,
) -> Vec<T> {
    let size = std::mem::size_of::<T>();
    let mut out = Vec::with_capacity(count);
    for c in 0..count {
        let p = order(c) * size;
        let mut x = T::zeroed();
        bytemuck::bytes_of_mut(&mut x).copy_from_slice(&raw[p..p + size]);
        out.push(if swap { swapped(x) } else { x });
    }
    out
}

/// `x` with its bytes reversed: a value of the other byte order.
fn swapped<T: bytemuck::Pod>(mut x: T) -> T {
    bytemuck::bytes_of_mut(&mut x).reverse();
    x
}

/// File position of C-order element `c` (identity unless Fortran order).
fn c_order_index(shape: &[usize], fortran: bool, c: usize) -> usize {
    if !fortran || shape.len() < 2 {
        return c;
    }
    // Multi-index from C order (last axis fastest), then Fortran offset
    // (first axis fastest).
    let mut rem = c;
    let mut idx = [0usize; 8];
    let nd = shape.len().min(8);
    for ax in (0..nd).rev() {
        idx[ax] = rem % shape[ax].max(1);
        rem /= shape[ax].max(1);
    }
    let mut off = 0;
    let mut stride = 1;
    for ax in 0..nd {
        off += idx[ax] * stride;
        stride *= shape[ax];
    }
    off
}

struct Header {
    descr: String,
    fortran: bool,
    shape: Vec<usize>,
}

/// Parses the header dictionary, e.g.
/// `{'descr': '<f4', 'fortran_order': False, 'shape': (10, 3), }`.
fn parse_header(text: &str) -> Result<Header, String> {
    // As numpy reads it (`ast.literal_eval`): whitespace around the
    // dictionary, no NUL padding.
    let t = text.trim();
    let inner = t
        .strip_prefix('{')
        .and_then(|s| s.strip_suffix('}'))
        .ok_or("header is not a dictionary")?;
    let mut descr = None;
    let mut fortran = None;
    let mut shape = None;
    let mut rest = inner.trim();
    while !rest.is_empty() {
        let (key, after) = quoted(rest).ok_or("expected a quoted key")?;
        let after = after
            .trim_start()
            .strip_prefix(':')
            .ok_or("expected ':' after a key")?
            .trim_start();
        let given = match key {
            "descr" => descr.is_some(),
            "fortran_order" => fortran.is_some(),
            "shape" => shape.is_some(),
            _ => false,
        };
        if given {
            return Err(format!("key {key:?} given twice"));
        }
        rest = match key {
            "descr" => {
                let (v, a) = quoted(after)
                    .ok_or("descr must be a string (structured dtypes are not supported)")?;
                descr = Some(v.to_string());
                a
            }
            "fortran_order" => {
                if let Some(a) = after.strip_prefix("True") {
                    fortran = Some(true);
                    a
                } else if let Some(a) = after.strip_prefix("False") {
                    fortran = Some(false);
                    a
                } else {
                    return Err("fortran_order must be True or False".into());
                }
            }
            "shape" => {
                let body = after.strip_prefix('(').ok_or("shape must be a tuple")?;
                let close = body.find(')').ok_or("shape tuple is not closed")?;
                let dims = tuple_dims(&body[..close])?;
                if dims.len() > 8 {
                    return Err(format!(
                        "{} dimensions (at most 8 are supported)",
                        dims.len()
                    ));
                }
                shape = Some(dims);
                &body[close + 1..]
            }
            other => return Err(format!("unexpected key {other:?}")),
        };
        rest = rest.trim_start();
        if !rest.is_empty() {
            rest = rest
                .strip_prefix(',')
                .ok_or("expected ',' between the header's items")?
                .trim_start();
        }
    }
    Ok(Header {
        descr: descr.ok_or("no 'descr'")?,
        fortran: fortran.ok_or("no 'fortran_order'")?,
        shape: shape.ok_or("no 'shape'")?,
    })
}

/// The dimensions of a shape tuple's inside, written as Python writes a
/// tuple: `` (none), `d,` (one: its comma is what makes it a tuple) or
/// `a, b` with an optional trailing comma; each a decimal integer without
/// leading zeros (Python 2's `L` suffix allowed).
fn tuple_dims(inside: &str) -> Result<Vec<usize>, String> {
    let inside = inside.trim();
    if inside.is_empty() {
        return Ok(Vec::new());
    }
    let parts: Vec<&str> = inside.split(',').map(str::trim).collect();
    let (items, trailing) = match parts.split_last() {
        Some((&"", items)) => (items, true),
        _ => (&parts[..], false),
    };
    // Quoted as Rust escapes them: messages stay one line.
    if items.is_empty() || items.iter().any(|p| p.is_empty()) {
        return Err(format!(
            "shape {:?} is not a tuple of integers",
            format!("({inside})")
        ));
    }
    if items.len() == 1 && !trailing {
        return Err(format!(
            "shape {:?} is not a tuple (a one-dimensional shape is written {:?})",
            format!("({inside})"),
            format!("({inside},)")
        ));
    }
    let mut dims = Vec::new();
    for &p in items {
        let digits = p.strip_suffix('L').unwrap_or(p);
        let digits = digits.strip_prefix('+').unwrap_or(digits);
        let d = Some(digits)
            .filter(|x| !x.is_empty() && x.bytes().all(|b| b.is_ascii_digit()))
            .filter(|x| x.len() == 1 || !x.starts_with('0'))
            .and_then(|x| x.parse::<usize>().ok())
            .ok_or_else(|| format!("shape entry {p:?} is not a non-negative integer"))?;
        dims.push(d);
    }
    Ok(dims)
}

/// A '…' or "…" string at the start of `s`, and what follows it.
fn quoted(s: &str) -> Option<(&str, &str)> {
    let q = s.chars().next().filter(|c| *c == '\'' || *c == '"')?;
    let body = &s[1..];
    let end = body.find(q)?;
    Some((&body[..end], &body[end + 1..]))
}

/// Scalars orient can write.
pub trait Element: bytemuck::Pod {
    /// The dtype written for this type.
    const DTYPE: Dtype;
}
impl Element for f32 {
    const DTYPE: Dtype = Dtype::F32;
}
impl Element for f64 {
    const DTYPE: Dtype = Dtype::F64;
}
impl Element for u32 {
    const DTYPE: Dtype = Dtype::U32;
}

/// A shape as Python writes a tuple: `(3,)`, `(2, 4)`, `()`.
pub fn shape_text(shape: &[usize]) -> String {
    match shape {
        [d] => format!("({d},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// The header bytes (magic, version, length, padded dictionary) for an
/// array of `shape` and `dtype`, little-endian and C order.
pub fn header(shape: &[usize], dtype: Dtype) -> Vec<u8> {
    let dims = shape_text(shape);
    framed(format!(
        "{{'descr': '{}', 'fortran_order': False, 'shape': {dims}, }}",
        dtype.descr()
    ))
}

/// The header bytes for the dictionary text `dict`: magic, version (1.0,
/// or 2.0 when its length needs 4 bytes), length, and `dict` padded with
/// spaces and a newline so that the data starts at a multiple of 64.
fn framed(mut dict: String) -> Vec<u8> {
    let v1 = dict.len() + 64 <= 65535;
    let prefix = if v1 { 10 } else { 12 };
    let total = (prefix + dict.len() + 1).div_ceil(64) * 64;
    while prefix + dict.len() + 1 < total {
        dict.push(' ');
    }
    dict.push('\n');
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(MAGIC);
    if v1 {
        out.extend_from_slice(&[1, 0]);
        out.extend_from_slice(&(dict.len() as u16).to_le_bytes());
    } else {
        out.extend_from_slice(&[2, 0]);
        out.extend_from_slice(&(dict.len() as u32).to_le_bytes());
    }
    out.extend_from_slice(dict.as_bytes());
    out
}

/// Writes `data` as a `.npy` array of `shape` (little-endian, C order).
pub fn write<T: Element>(w: &mut impl Write, shape: &[usize], data: &[T]) -> std::io::Result<()> {
    check_count(shape, data.len())?;
    w.write_all(&header(shape, T::DTYPE))?;
    write_values(w, data)
}

/// Whether `shape` holds `len` values (an `InvalidInput` error naming
/// both if not), as [`write()`] checks before writing anything.
pub fn check_count(shape: &[usize], len: usize) -> std::io::Result<()> {
    let count: usize = shape.iter().product();
    if count != len {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("shape {shape:?} holds {count} values, got {len}"),
        ));
    }
    Ok(())
}

/// Writes values little-endian, as the data after a [`header`] (for
/// writing an array a piece at a time).
pub fn write_values<T: Element>(w: &mut impl Write, data: &[T]) -> std::io::Result<()> {
    if cfg!(target_endian = "little") {
        w.write_all(bytemuck::cast_slice(data))
    } else {
        for x in data {
            let mut b = bytemuck::bytes_of(x).to_vec();
            b.reverse();
            w.write_all(&b)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A .npy file with this header dictionary (framed as the writer frames
    /// its own) and `data` after it.
    fn file(dict: &str, data: &[u8]) -> Vec<u8> {
        let mut b = framed(dict.to_string());
        b.extend(data);
        b
    }

    fn header_error(dict: &str) -> String {
        match parse(&file(dict, &[0; 64]), "f.npy") {
            Err(NpyError::BadHeader { reason, .. }) => reason,
            other => panic!("{dict}: expected a bad header, got {other:?}"),
        }
    }

    /// Headers numpy's reader (`ast.literal_eval`) refuses are refused:
    /// items without commas, shapes that are no tuple of integers, NUL
    /// padding, leading zeros.
    #[test]
    fn headers_numpy_refuses_are_refused() {
        let d = |rest: &str| format!("{{'descr': '<f4', 'fortran_order': False, {rest}}}");
        for (dict, reason) in [
            (
                "{'descr': '<f4' 'fortran_order': False, 'shape': (2, 4), }".to_string(),
                "expected ',' between",
            ),
            (d("'shape': (2,,4), "), "not a tuple of integers"),
            (d("'shape': (,), "), "not a tuple of integers"),
            (d("'shape': (1,,), "), "not a tuple of integers"),
            (d("'shape': (8), "), "is written \"(8,)\""),
            (
                d("'shape': (3, \n, 0), "),
                "\"(3, \\n, 0)\" is not a tuple of integers",
            ),
            (
                d("'shape': (02, 4), "),
                "\"02\" is not a non-negative integer",
            ),
            (
                d("'shape': (2, -4), "),
                "\"-4\" is not a non-negative integer",
            ),
            (
                "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 4), }\0\0".to_string(),
                "not a dictionary",
            ),
        ] {
            let got = header_error(&dict);
            assert!(got.contains(reason), "{dict:?}: {got}");
        }
    }

    /// What numpy writes and reads: tuples of any length, trailing commas
    /// or none, Python 2's `L`, any key order.
    #[test]
    fn tuple_shapes_as_python_writes_them() {
        let cases: [(&str, &[usize]); 7] = [
            ("()", &[]),
            ("(0,)", &[0]),
            ("(3,)", &[3]),
            ("(2, 4)", &[2, 4]),
            ("(2, 4,)", &[2, 4]),
            ("(1L, 4L)", &[1, 4]),
            ("(+2, 0, 4)", &[2, 0, 4]),
        ];
        for (shape, dims) in cases {
            let dict = format!("{{'shape': {shape}, 'fortran_order': False, 'descr': '<f4'}}");
            let a = parse(&file(&dict, &[0; 64]), "f.npy").unwrap();
            assert_eq!(a.shape, dims, "{dict}");
        }
    }

    /// The spellings of float32, float64 and uint32 numpy reads, in their
    /// byte orders; other dtypes are refused by name.
    #[test]
    fn dtype_spellings() {
        let native = cfg!(target_endian = "big");
        for (descr, want) in [
            ("<f4", Some((Dtype::F32, false))),
            (">f4", Some((Dtype::F32, true))),
            ("=f4", Some((Dtype::F32, native))),
            ("|f4", Some((Dtype::F32, native))),
            ("f4", Some((Dtype::F32, native))),
            ("<f", Some((Dtype::F32, false))),
            ("float32", Some((Dtype::F32, native))),
            ("<f8", Some((Dtype::F64, false))),
            (">d", Some((Dtype::F64, true))),
            ("float64", Some((Dtype::F64, native))),
            ("<u4", Some((Dtype::U32, false))),
            ("uint32", Some((Dtype::U32, native))),
            ("<f2", None),
            ("<i4", None),
            ("|u1", None),
            ("<c8", None),
            (">float32", None),
            ("", None),
        ] {
            assert_eq!(dtype_of(descr), want, "{descr:?}");
        }
        let data: Vec<u8> = 1.5f32.to_be_bytes().repeat(2);
        let a = parse(
            &file(
                "{'descr': '>f', 'fortran_order': False, 'shape': (2,), }",
                &data,
            ),
            "f.npy",
        )
        .unwrap();
        assert_eq!(a.data.to_f64(), [1.5, 1.5]);
    }

    /// A file cut inside its magic or version is a .npy file cut short,
    /// not "not a .npy file"; other short files are.
    #[test]
    fn files_cut_inside_the_magic() {
        for n in 1..8 {
            let err = parse(
                &MAGIC[..n.min(6)]
                    .iter()
                    .chain(&[1u8, 0][..n.saturating_sub(6)])
                    .copied()
                    .collect::<Vec<u8>>(),
                "f.npy",
            )
            .unwrap_err();
            assert!(
                err.to_string().contains("file ends inside the header"),
                "{n}: {err}"
            );
        }
        for bytes in [&b""[..], b"\x93NUMPX\x01\x00", b"hello"] {
            let err = parse(bytes, "f.npy").unwrap_err();
            assert!(matches!(err, NpyError::BadMagic(_)), "{bytes:?}: {err}");
        }
        let short = file(
            "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 4), }",
            &[0; 8],
        );
        let err = parse(&short, "f.npy").unwrap_err().to_string();
        assert!(
            err.contains("shape (2, 4) needs 32 bytes, found 8"),
            "{err}"
        );
    }
}
