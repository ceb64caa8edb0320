//! Reading the text files vbf takes (a design, a sweep spec, a measured CSV), with errors
//! that name the file and say what is wrong with it.

use crate::error::{Result, VbfError};
use std::path::Path;

/// The largest text file vbf reads (a design, a sweep spec, a measured CSV of ~10⁶ rows).
pub const MAX_TEXT_BYTES: u64 = 256 * 1024 * 1024;

const BYTE_ORDER_MARK: &[u8] = b"\xef\xbb\xbf";

/// The text of `path`, UTF-8, a leading byte-order mark dropped (editors on Windows may
/// start a UTF-8 file with one; TOML, which does not allow it, had called the file's
/// first line an "Invalid statement"). Only regular files of at most [`MAX_TEXT_BYTES`]:
/// `/dev/zero` or a FIFO would be read forever. `hint` is added to the message of a file
/// that is not UTF-8 (`"; save the CSV as UTF-8"`).
pub fn read_text(path: &Path, hint: &str) -> Result<String> {
    let shown = path.display();
    let cannot = |e: std::io::Error| {
        // The OS's description without Rust's " (os error N)".
        let text = e.to_string();
        let reason = text.split(" (os error").next().unwrap_or(&text).to_string();
        VbfError::model(format!("{shown}: cannot read: {reason}"))
    };
    let info = std::fs::metadata(path).map_err(cannot)?;
    if !info.is_file() {
        let what = if info.is_dir() { " (a directory)" } else { "" };
        return Err(VbfError::model(format!("{shown}: not a regular file{what}")));
    }
    if info.len() > MAX_TEXT_BYTES {
        return Err(VbfError::model(format!(
            "{shown}: {:.0} MiB, more than a text input of vbf can be ({} MiB)",
            info.len() as f64 / 1048576.0,
            MAX_TEXT_BYTES / 1048576
        )));
    }
    let bytes = std::fs::read(path).map_err(cannot)?;
    let skip = if bytes.starts_with(BYTE_ORDER_MARK) { BYTE_ORDER_MARK.len() } else { 0 };
    match std::str::from_utf8(&bytes[skip..]) {
        Ok(text) => Ok(text.to_string()),
        Err(e) => {
            // Counted in the file, mark included; the reasons as Python's decoder gives them.
            let at = skip + e.valid_up_to();
            let lead = bytes[at];
            let reason = match e.error_len() {
                None => "unexpected end of data",
                Some(_) if (0x80..0xc2).contains(&lead) || lead >= 0xf5 => "invalid start byte",
                Some(_) => "invalid continuation byte",
            };
            Err(VbfError::model(format!("{shown}: not a text file in UTF-8 (byte {at}: {reason}{hint})")))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn files_are_read_and_refused_by_name() {
        let dir = std::env::temp_dir().join(format!("vbf-text-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("bom.toml");
        std::fs::write(&file, b"\xef\xbb\xbf[bowl]\n").unwrap();
        assert_eq!(read_text(&file, "").unwrap(), "[bowl]\n");
        std::fs::write(&file, b"\xef\xbb\xbf[bowl]\xff").unwrap();
        assert!(read_text(&file, "").unwrap_err().to_string().ends_with("not a text file in UTF-8 (byte 9: invalid start byte)"));
        std::fs::write(&file, b"ab\xc3(").unwrap();
        assert!(read_text(&file, "; save as UTF-8").unwrap_err().to_string().ends_with("(byte 2: invalid continuation byte; save as UTF-8)"));
        std::fs::write(&file, b"ab\xe2\x82").unwrap();
        assert!(read_text(&file, "").unwrap_err().to_string().ends_with("(byte 2: unexpected end of data)"));
        assert!(read_text(&dir, "").unwrap_err().to_string().ends_with("not a regular file (a directory)"));
        assert!(read_text(&dir.join("missing"), "").unwrap_err().to_string().ends_with("cannot read: No such file or directory"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
