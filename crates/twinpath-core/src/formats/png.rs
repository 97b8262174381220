//! PNG out (ISO/IEC 15948, the W3C PNG specification), encoded by the `png`
//! crate: 8-bit RGB images with `tEXt` chunks, as the cost-map images are
//! written (the `render` module draws them).

use std::io::Write;

use crate::stop::{Stop, Stopped};

/// `pixels`, 8-bit RGB rows from the top, as a PNG of `width × height`;
/// `texts` become `tEXt` chunks, keyword and text.
///
/// Panics when `pixels` is not `3 · width · height` bytes or a keyword is
/// not 1–79 Latin-1 characters: both are the caller's bugs, since into
/// memory nothing else can fail.
pub fn rgb(pixels: &[u8], width: u32, height: u32, texts: &[(&str, String)]) -> Vec<u8> {
    rgb_until(pixels, width, height, texts, &Stop::never()).expect("never stopped")
}

/// Rows compressed between two looks at the stop: a few milliseconds of
/// deflate at the widest image.
const ROWS_PER_STEP: usize = 64;

/// [`rgb`], given up once `stop` is raised: looked at before every
/// [`ROWS_PER_STEP`] rows are compressed.
pub fn rgb_until(
    pixels: &[u8],
    width: u32,
    height: u32,
    texts: &[(&str, String)],
    stop: &Stop,
) -> Result<Vec<u8>, Stopped> {
    assert_eq!(
        pixels.len(),
        3 * width as usize * height as usize,
        "RGB rows"
    );
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, width, height);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    for (keyword, text) in texts {
        enc.add_text_chunk((*keyword).into(), text.clone())
            .expect("valid text chunk");
    }
    let mut writer = enc.write_header().expect("png header to memory");
    {
        let mut stream = writer.stream_writer().expect("png stream to memory");
        for rows in pixels.chunks((3 * width as usize * ROWS_PER_STEP).max(1)) {
            stop.check()?;
            stream.write_all(rows).expect("png data to memory");
        }
        stream.finish().expect("png data to memory");
    }
    writer.finish().expect("png end to memory");
    Ok(out)
}
