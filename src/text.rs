//! Text that people and programs read: numbers in messages printed short whatever
//! their magnitude (`1e-320`, not three hundred zeros), and CSV tables whose fields are
//! quoted where they must be (a path or a name with a comma stays one field).

/// `v` in at most about a dozen characters: plain notation from 10⁻⁴ to 10⁷, scientific
/// outside it, six significant digits at most; `NaN`, `inf` and `-inf` as themselves.
pub fn num(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if a == 0.0 {
        return "0".into();
    }
    if (1e-4..1e7).contains(&a) {
        let plain = format!("{v}");
        if plain.len() <= 10 {
            return plain;
        }
        let digits = (5 - a.log10().floor() as i32).clamp(0, 9) as usize;
        let fixed = format!("{v:.digits$}");
        let trimmed = fixed.trim_end_matches('0').trim_end_matches('.');
        return trimmed.to_string();
    }
    let sci = format!("{v:e}");
    if sci.len() <= 12 { sci } else { format!("{v:.5e}") }
}

/// `v` with `decimals` decimals where that is short (|v| < 10⁷), else as [`num`] does.
pub fn fixed(v: f64, decimals: usize) -> String {
    if v.is_finite() && v.abs() < 1e7 {
        format!("{v:.decimals$}")
    } else {
        num(v)
    }
}

/// A CSV table in memory, written by the `csv` crate: every row has the header's
/// number of fields, and a field holding a comma, quote or line break is quoted.
pub struct CsvTable {
    w: csv::Writer<Vec<u8>>,
}

impl CsvTable {
    /// A table with this header row.
    pub fn new<I, S>(header: I) -> CsvTable
    where
        I: IntoIterator<Item = S>,
        S: AsRef<str>,
    {
        let mut t = CsvTable {
            w: csv::WriterBuilder::new().flexible(false).from_writer(Vec::new()),
        };
        t.row(header);
        t
    }

    /// Appends one row.
    pub fn row<I, S>(&mut self, fields: I)
    where
        I: IntoIterator<Item = S>,
        S: AsRef<str>,
    {
        // Invariant: writing to memory cannot fail, and every caller builds its rows
        // from the same columns as its header (the writer is not flexible, so a
        // mismatch is a bug that the tests of each table catch).
        if let Err(e) = self.w.write_record(fields.into_iter().map(|f| f.as_ref().to_owned())) {
            unreachable!("CSV row: {e}");
        }
    }

    /// The table's text.
    pub fn finish(self) -> String {
        match self.w.into_inner() {
            Ok(bytes) => String::from_utf8_lossy(&bytes).into_owned(),
            Err(e) => unreachable!("CSV table in memory: {e}"),
        }
    }
}

/// Escapes text for XML and HTML.
pub fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::{CsvTable, fixed, num};

    #[test]
    fn csv_fields_with_commas_quotes_and_newlines_stay_one_field() {
        let mut t = CsvTable::new(["a", "b"]);
        t.row(["d,x/front_001.exoproj", "say \"hi\"\nthere"]);
        let text = t.finish();
        let mut r = csv::Reader::from_reader(text.as_bytes());
        let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
        assert_eq!(rows.len(), 1);
        assert_eq!(&rows[0][0], "d,x/front_001.exoproj");
        assert_eq!(&rows[0][1], "say \"hi\"\nthere");
    }

    #[test]
    fn every_magnitude_prints_short_and_reads_back_close() {
        for v in [
            0.0,
            1.0,
            -2.5,
            0.1,
            0.30000000000000004,
            123.456789012,
            1e-320,
            -1e308,
            1e300,
            6.02e23,
            1e-4,
            9.99e6,
            1.0e7,
            5e-5,
            1.234567891234,
            f64::MIN_POSITIVE,
        ] {
            let s = num(v);
            assert!(s.len() <= 12, "{v} printed as {s}");
            let back: f64 = s.parse().unwrap_or(f64::NAN);
            let err = if v == 0.0 { back.abs() } else { ((back - v) / v).abs() };
            assert!(err < 1e-5, "{v} printed as {s} reads back as {back}");
        }
        assert_eq!(num(1e-320), "1e-320");
        assert_eq!(num(0.5), "0.5");
        assert_eq!(num(f64::NAN), "NaN");
        assert_eq!(fixed(1.23456, 3), "1.235");
        assert_eq!(fixed(1e308, 3), "1e308");
    }
}
