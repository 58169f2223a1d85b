//! The CSV files a config names (`trajectory.file` poses, `forward.file` forces): one way to
//! open them, so that every reader accepts the same dialect and names the file the same way.

use std::path::Path;

/// A CSV reader over a whole file's text.
pub type Reader = csv::Reader<std::io::Cursor<Vec<u8>>>;

/// `path => (reader, header)`: the file read whole, a reader over it (first row the header,
/// cells trimmed, lines starting with `#` skipped) and the header row. Errors name the file:
/// `"<path>: cannot read: …"`, `"<path>: header: …"`.
pub fn open(path: &Path) -> Result<(Reader, csv::StringRecord), String> {
    let shown = path.display();
    let bytes = std::fs::read(path).map_err(|e| format!("{shown}: cannot read: {e}"))?;
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(std::io::Cursor::new(bytes));
    let headers = rdr
        .headers()
        .map_err(|e| format!("{shown}: header: {e}"))?
        .clone();
    Ok((rdr, headers))
}
