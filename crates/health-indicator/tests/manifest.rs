//! Manifests as spreadsheets save them: a UTF-8 byte-order mark, quoted fields. Found by
//! trying the tool off its default path.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use health_indicator::condition::{ManifestNeeds, parse_manifest};

/// "CSV UTF-8" from a spreadsheet starts with a byte-order mark: the manifest was refused as
/// `manifest row 1, column `\u{feff}path`: unknown column 1`, the mark invisible in the
/// message. It is skipped now.
#[test]
fn a_byte_order_mark_is_skipped() {
    let rows = parse_manifest(
        "\u{feff}path,condition\r\na.zip,High\r\n",
        ManifestNeeds::default(),
    )
    .unwrap();
    assert_eq!(rows.len(), 1);
    assert_eq!(
        (rows[0].path.as_str(), rows[0].condition.as_str()),
        ("a.zip", "High")
    );
}

/// A path with a comma, quoted as every CSV writer (and gearlab's own tables) quotes it, was
/// refused as `3 fields, the header has 2`. Quoted fields are read; a quote left open or text
/// after a closing quote is an error naming the line.
#[test]
fn quoted_fields_are_read_and_broken_quotes_named() {
    let rows = parse_manifest(
        "path,condition,state\n\"run 1, left/a,b.zip\",\"High \"\"A\"\"\",healthy\n  \"x.zip\" , Low , chipped\n",
        ManifestNeeds { state: true },
    )
    .unwrap();
    assert_eq!(rows[0].path, "run 1, left/a,b.zip");
    assert_eq!(rows[0].condition, "High \"A\"");
    assert_eq!(rows[1].path, "x.zip");
    assert_eq!(rows[1].condition, "Low");
    assert_eq!(rows[1].state.as_deref(), Some("chipped"));
    for (text, want) in [
        (
            "path,condition\n\"a.zip,High\n",
            "manifest row 2, column `row`: a quoted field is not closed",
        ),
        (
            "path,condition\n\"a\"b.zip,High\n",
            "manifest row 2, column `row`: 'b' after the closing quote of field 1",
        ),
    ] {
        let e = parse_manifest(text, ManifestNeeds::default())
            .unwrap_err()
            .to_string();
        assert!(e.starts_with(want), "{e}");
    }
    // unquoted fields as before: trimmed, and a row of the wrong length named
    let e = parse_manifest("path,condition\na.zip,High,x\n", ManifestNeeds::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("3 fields, the header has 2"), "{e}");
}
