//! The grey images a Nav2 map names, decoded as ROS `map_server`
//! (`nav2_map_server`'s `map_io`) reads them: binary and plain PGM
//! (Netpbm, P5 and P2, 8 or 16 bit) and PNG (grey or colour, 8 or 16 bit),
//! first row the top of the map.
//!
//! PGM is decoded here, PNG by the `png` crate. The `image` crate was
//! weighed and not taken: its PNG path is this same `png` crate, its PNM
//! decoder returns samples unscaled by maxval and refuses a P2 sample above
//! it (this reader scales `v · 255 / maxval` and clamps, as before), and its
//! errors do not name what this reader's answers name (the byte count a
//! raster needs, the header field that is not a number). Both decoders read
//! the image's size before its raster, so a size limit is checked before
//! anything is allocated for the pixels; `png::Decoder::new_with_limits`
//! takes a memory budget too.

use thiserror::Error;

/// Most pixels a map image may have.
pub const MAX_MAP_PIXELS: usize = 64 << 20;

/// A grey image: width, height and values, first row the top.
#[derive(Debug, Clone, PartialEq)]
pub struct Grey {
    /// Pixels across.
    pub width: usize,
    /// Pixels down.
    pub height: usize,
    /// 8-bit grey values, row by row from the top.
    pub values: Vec<u8>,
}

/// The kinds of image a map may name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImageKind {
    /// Netpbm greymap, P5 or P2.
    Pgm,
    /// Portable Network Graphics.
    Png,
}

impl std::fmt::Display for ImageKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ImageKind::Pgm => "PGM",
            ImageKind::Png => "PNG",
        })
    }
}

/// Why a map image cannot be read.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ImageError {
    /// Neither PGM nor PNG by its first bytes.
    #[error("the image is neither PGM (P5, P2) nor PNG")]
    UnknownKind,
    /// Empty, or more pixels than the limit (read from the header, before
    /// the raster is decoded).
    #[error("{kind} of {width} x {height} pixels: a map image needs 1 to {limit} pixels")]
    Size {
        /// PGM or PNG.
        kind: ImageKind,
        /// Pixels across.
        width: usize,
        /// Pixels down.
        height: usize,
        /// The most pixels allowed.
        limit: usize,
    },
    /// A PGM header field (width, height, maxval) that is not a number.
    #[error("PGM header field at byte {0} is not a number")]
    Header(usize),
    /// A PGM maxval outside 1..=65535.
    #[error("PGM maxval {0}")]
    Maxval(usize),
    /// A P5 raster shorter than its header says.
    #[error("PGM raster has {got} bytes, needs {need}")]
    ShortRaster {
        /// Bytes present.
        got: usize,
        /// Bytes needed.
        need: usize,
    },
    /// A P2 raster that is not ASCII text.
    #[error("P2 raster is not text")]
    PlainNotText,
    /// A P2 raster holding a value that is not a number.
    #[error("P2 raster holds a value that is not a number")]
    PlainNotNumber,
    /// A P2 raster with fewer values than its header says.
    #[error("P2 raster has {got} values, needs {need}")]
    ShortPlain {
        /// Values present.
        got: usize,
        /// Values needed.
        need: usize,
    },
    /// The PNG decoder's complaint.
    #[error("PNG: {0}")]
    Png(String),
    /// A PNG whose decoded frame would not fit in memory.
    #[error("PNG too large")]
    PngTooLarge,
}

/// Decodes a PGM or PNG by its first bytes, if it has at most `max_pixels`
/// pixels (and at most [`MAX_MAP_PIXELS`]): the size is read from the
/// header (PGM's, PNG's IHDR) and checked before anything is allocated for
/// the raster.
pub fn decode(bytes: &[u8], max_pixels: usize) -> Result<Grey, ImageError> {
    let limit = max_pixels.min(MAX_MAP_PIXELS);
    if bytes.starts_with(b"P5") || bytes.starts_with(b"P2") {
        decode_pgm(bytes, limit)
    } else if bytes.starts_with(b"\x89PNG") {
        decode_png(bytes, limit)
    } else {
        Err(ImageError::UnknownKind)
    }
}

/// The bytes decoding `bytes` allocates at its peak, read from its header
/// alone: a PNG's decoded frame and the grey raster, a PGM's raster; 0 when
/// the header cannot be read (the decode then says why).
pub fn decoded_bytes(bytes: &[u8]) -> u64 {
    if bytes.starts_with(b"\x89PNG") {
        let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
        decoder.read_info().map_or(0, |r| {
            let (w, h) = (r.info().width as u64, r.info().height as u64);
            r.output_buffer_size().map_or(u64::MAX, |b| b as u64) + w * h
        })
    } else {
        pgm_header(bytes).map_or(0, |([w, h, _], _)| (w * h) as u64)
    }
}

/// Whether `width × height` is a size a map image may have.
fn check_size(
    kind: ImageKind,
    width: usize,
    height: usize,
    limit: usize,
) -> Result<(), ImageError> {
    if width == 0 || height == 0 || width.saturating_mul(height) > limit {
        return Err(ImageError::Size {
            kind,
            width,
            height,
            limit,
        });
    }
    Ok(())
}

/// The PGM header's width, height and maxval, and where the raster starts
/// (after the one whitespace byte that ends the header).
fn pgm_header(bytes: &[u8]) -> Result<([usize; 3], usize), ImageError> {
    // Magic, then three numbers separated by whitespace and `#` comments.
    let mut fields = [0; 3];
    let mut i = 2;
    for field in &mut fields {
        while i < bytes.len() && (bytes[i].is_ascii_whitespace() || bytes[i] == b'#') {
            if bytes[i] == b'#' {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
            } else {
                i += 1;
            }
        }
        let start = i;
        while i < bytes.len() && bytes[i].is_ascii_digit() {
            i += 1;
        }
        *field = std::str::from_utf8(&bytes[start..i])
            .ok()
            .and_then(|t| t.parse().ok())
            .ok_or(ImageError::Header(start))?;
    }
    Ok((fields, i))
}

fn decode_pgm(bytes: &[u8], limit: usize) -> Result<Grey, ImageError> {
    let ([width, height, maxval], end) = pgm_header(bytes)?;
    check_size(ImageKind::Pgm, width, height, limit)?;
    if maxval == 0 || maxval > 65535 {
        return Err(ImageError::Maxval(maxval));
    }
    let n = width * height;
    let scale = |v: usize| (v * 255 / maxval) as u8;
    let values = if bytes.starts_with(b"P5") {
        binary_raster(&bytes[(end + 1).min(bytes.len())..], n, maxval > 255, scale)?
    } else {
        plain_raster(&bytes[end..], n, maxval, scale)?
    };
    Ok(Grey {
        width,
        height,
        values,
    })
}

/// P5 samples: one byte each, or two big-endian bytes when `wide`.
fn binary_raster(
    raster: &[u8],
    n: usize,
    wide: bool,
    scale: impl Fn(usize) -> u8,
) -> Result<Vec<u8>, ImageError> {
    let need = if wide { 2 * n } else { n };
    if raster.len() < need {
        return Err(ImageError::ShortRaster {
            got: raster.len(),
            need,
        });
    }
    Ok(if wide {
        raster[..need]
            .chunks(2)
            .map(|c| scale(usize::from(c[0]) << 8 | usize::from(c[1])))
            .collect()
    } else {
        raster[..n].iter().map(|v| scale(usize::from(*v))).collect()
    })
}

/// P2 samples: decimal numbers, a value above maxval taken as maxval.
fn plain_raster(
    raster: &[u8],
    n: usize,
    maxval: usize,
    scale: impl Fn(usize) -> u8,
) -> Result<Vec<u8>, ImageError> {
    let text = std::str::from_utf8(raster).map_err(|_| ImageError::PlainNotText)?;
    let values: Vec<u8> = text
        .split_ascii_whitespace()
        .take(n)
        .map(|t| t.parse::<usize>().map(|v| scale(v.min(maxval))))
        .collect::<Result<_, _>>()
        .map_err(|_| ImageError::PlainNotNumber)?;
    if values.len() < n {
        return Err(ImageError::ShortPlain {
            got: values.len(),
            need: n,
        });
    }
    Ok(values)
}

fn decode_png(bytes: &[u8], limit: usize) -> Result<Grey, ImageError> {
    let png_error = |e: png::DecodingError| ImageError::Png(e.to_string());
    let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    // Reads the chunks up to the first IDAT (the size is IHDR's), no pixels.
    let mut reader = decoder.read_info().map_err(png_error)?;
    let (width, height) = (reader.info().width as usize, reader.info().height as usize);
    check_size(ImageKind::Png, width, height, limit)?;
    let mut buf = vec![0; reader.output_buffer_size().ok_or(ImageError::PngTooLarge)?];
    let frame = reader.next_frame(&mut buf).map_err(png_error)?;
    let channels = frame.color_type.samples();
    // Grey, grey + alpha, RGB or RGBA: the mean of the colour channels.
    let colours = if channels >= 3 { 3 } else { 1 };
    let values = buf[..frame.buffer_size()]
        .chunks(channels)
        .map(|px| (px[..colours].iter().map(|v| u32::from(*v)).sum::<u32>() / colours as u32) as u8)
        .collect();
    Ok(Grey {
        width,
        height,
        values,
    })
}
