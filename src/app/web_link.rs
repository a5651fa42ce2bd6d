//! Shared links: a design carried in a URL fragment, `#design=<text>`, where the text is the
//! [`DesignFile`] TOML, raw-deflated (flate2, already a dependency for `.mat` files) and written
//! in unpadded base64url (RFC 4648 §5), so a teacher can send a link that opens a design.
//!
//! The encoding and decoding are plain Rust ([`encode`], [`decode`], [`design_in_fragment`]),
//! tested natively; a URL is user input, so every malformed, truncated or oversized text gives
//! a [`LinkError`], never a panic. The browser glue (reading `location.hash`, replacing it with
//! `history.replaceState`, the page URL for "Copy link") is at the end, for wasm32 only.

use std::io::{Read as _, Write as _};

use super::state::DesignFile;

/// The fragment's key: `#design=…`.
pub const KEY: &str = "design";

/// The most TOML a link may inflate to (a design with an embedded model is a few tens of
/// kilobytes; this stops a small crafted link from inflating to gigabytes).
pub const MAX_TOML_BYTES: usize = 4 << 20;

/// Why a link's design could not be read.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum LinkError {
    /// The text holds a character outside base64url, or a length no encoder writes.
    #[error("the link's design is not base64url text (character {0} of it); was the link cut or edited?")]
    NotBase64(usize),
    /// The compressed data is cut short or corrupted.
    #[error("the link's design is truncated or corrupted ({0}); was the link cut short?")]
    Corrupt(String),
    /// The design would inflate to more than [`MAX_TOML_BYTES`].
    #[error("the link's design is larger than {} MiB", MAX_TOML_BYTES >> 20)]
    TooLarge,
    /// The inflated text is not UTF-8.
    #[error("the link's design is not UTF-8 text")]
    NotUtf8,
    /// The text is not a valid design file (or its model does not load).
    #[error("the link's design is not valid: {0}")]
    BadDesign(String),
}

const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_";

/// Unpadded base64url of `bytes`.
pub fn base64url_encode(bytes: &[u8]) -> String {
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            chunk.get(1).copied().unwrap_or(0),
            chunk.get(2).copied().unwrap_or(0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        let chars = chunk.len() + 1;
        for i in 0..chars {
            out.push(char::from(ALPHABET[((n >> (18 - 6 * i)) & 63) as usize]));
        }
    }
    out
}

fn sextet(c: u8) -> Option<u32> {
    let v = match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'-' => 62,
        b'_' => 63,
        _ => return None,
    };
    Some(u32::from(v))
}

/// The bytes of unpadded base64url `text` (trailing `=` padding is accepted).
///
/// # Errors
/// [`LinkError::NotBase64`] with the 1-based position of the first bad character, or of the
/// last one when the length is impossible (one character left over).
pub fn base64url_decode(text: &str) -> Result<Vec<u8>, LinkError> {
    let text = text.trim_end_matches('=');
    let bytes = text.as_bytes();
    if bytes.len() % 4 == 1 {
        return Err(LinkError::NotBase64(bytes.len()));
    }
    let mut out = Vec::with_capacity(bytes.len() / 4 * 3 + 2);
    for (k, chunk) in bytes.chunks(4).enumerate() {
        let mut n = 0u32;
        for (i, &c) in chunk.iter().enumerate() {
            let v = sextet(c).ok_or(LinkError::NotBase64(4 * k + i + 1))?;
            n |= v << (18 - 6 * i);
        }
        let [_, b0, b1, b2] = n.to_be_bytes();
        out.extend_from_slice(&[b0, b1, b2][..chunk.len() - 1]);
    }
    Ok(out)
}

/// The link text of a design: its TOML, raw-deflated, in base64url.
pub fn encode(design: &DesignFile) -> String {
    let toml = design.to_toml_string();
    let mut z = flate2::write::DeflateEncoder::new(Vec::new(), flate2::Compression::best());
    // Writing into a Vec cannot fail.
    let deflated = z
        .write_all(toml.as_bytes())
        .and_then(|()| z.finish())
        .unwrap_or_default();
    base64url_encode(&deflated)
}

/// The design in a link text made by [`encode`].
///
/// # Errors
/// A [`LinkError`] naming what is wrong with the text.
pub fn decode(text: &str) -> Result<DesignFile, LinkError> {
    let deflated = base64url_decode(text)?;
    let mut toml = Vec::new();
    let limit = MAX_TOML_BYTES as u64 + 1;
    flate2::read::DeflateDecoder::new(deflated.as_slice())
        .take(limit)
        .read_to_end(&mut toml)
        .map_err(|e| LinkError::Corrupt(e.to_string()))?;
    if toml.len() > MAX_TOML_BYTES {
        return Err(LinkError::TooLarge);
    }
    let toml = String::from_utf8(toml).map_err(|_| LinkError::NotUtf8)?;
    let design = DesignFile::from_toml_str(&toml).map_err(LinkError::BadDesign)?;
    // A design whose model does not load opens nothing: say so here, not later.
    design.model().map_err(LinkError::BadDesign)?;
    Ok(design)
}

/// The fragment (`#…`, the `#` optional) for a design: `#design=…`.
pub fn fragment(design: &DesignFile) -> String {
    format!("#{KEY}={}", encode(design))
}

/// The design a URL fragment carries: `None` when it has no `design=` part (an empty
/// fragment, another app's anchor), else the decoded design or why it could not be read.
/// Parts are separated by `&`; the first `design=` counts.
pub fn design_in_fragment(fragment: &str) -> Option<Result<DesignFile, LinkError>> {
    let fragment = fragment.strip_prefix('#').unwrap_or(fragment);
    let value = fragment
        .split('&')
        .find_map(|part| part.strip_prefix(KEY)?.strip_prefix('='))?;
    Some(decode(value))
}

/// The page URL with its fragment replaced by `fragment` (`#…`).
pub fn with_fragment(url: &str, fragment: &str) -> String {
    let base = url.split_once('#').map_or(url, |(base, _)| base);
    format!("{base}{fragment}")
}

/// The browser side: the page's fragment and URL.
#[cfg(target_arch = "wasm32")]
pub mod browser {
    /// The page's `location.hash` (`#…`, or empty).
    pub fn hash() -> Option<String> {
        web_sys::window()?.location().hash().ok()
    }

    /// The page's URL (`location.href`).
    pub fn href() -> Option<String> {
        web_sys::window()?.location().href().ok()
    }

    /// Replaces the page URL's fragment without a new history entry (no `hashchange`, no
    /// reload): `history.replaceState(null, "", fragment)`. (Called through `js_sys`: web-sys's
    /// `History` feature would rebuild web-sys and everything above it for one call.)
    ///
    /// # Errors
    /// The browser's message (e.g. too many calls in a short time).
    pub fn replace_fragment(fragment: &str) -> Result<(), String> {
        use wasm_bindgen::{JsCast as _, JsValue};
        let window = web_sys::window().ok_or("no window")?;
        let history = js_sys::Reflect::get(&window, &"history".into())
            .map_err(|_| "no window.history".to_string())?;
        let replace: js_sys::Function = js_sys::Reflect::get(&history, &"replaceState".into())
            .ok()
            .and_then(|f| f.dyn_into().ok())
            .ok_or("no history.replaceState")?;
        replace
            .call3(&history, &JsValue::NULL, &"".into(), &fragment.into())
            .map(|_| ())
            .map_err(|e| format!("could not update the page URL: {e:?}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::app::state::with_studio_ranges;
    use crate::core::design::pipeline::DesignInputs;

    fn paper() -> DesignFile {
        DesignFile {
            model_name: "elastic_transport.toml".into(),
            model_toml: None,
            tau_s: 0.05,
            presentation: false,
            inputs: with_studio_ranges(DesignInputs::default()),
            requirements: Default::default(),
        }
    }

    #[test]
    fn base64url_round_trips_every_length() {
        let data: Vec<u8> = (0..=255u8).rev().chain(0..=255).collect();
        for n in 0..40 {
            let enc = base64url_encode(&data[..n]);
            assert!(enc.bytes().all(|c| sextet(c).is_some()), "{enc}");
            assert_eq!(enc.len(), (4 * n).div_ceil(3));
            assert_eq!(base64url_decode(&enc).unwrap(), &data[..n]);
        }
        // RFC 4648 test vectors (base64url alphabet, no padding).
        assert_eq!(base64url_encode(b"foobar"), "Zm9vYmFy");
        assert_eq!(base64url_encode(b"fo"), "Zm8");
        assert_eq!(base64url_encode(&[0xfb, 0xff]), "-_8");
        assert_eq!(base64url_decode("Zm8=").unwrap(), b"fo");
    }

    #[test]
    fn base64url_rejects_what_no_encoder_writes() {
        assert_eq!(base64url_decode("Zm9v!mFy"), Err(LinkError::NotBase64(5)));
        assert_eq!(base64url_decode("Zm9v+mFy"), Err(LinkError::NotBase64(5)));
        assert_eq!(base64url_decode("Zm9vY"), Err(LinkError::NotBase64(5)));
        assert_eq!(base64url_decode("é"), Err(LinkError::NotBase64(1)));
    }

    #[test]
    fn a_design_round_trips_through_a_link() {
        let mut d = paper();
        d.inputs.classical.k22 = 0.123_456_789;
        d.tau_s = 0.07;
        d.presentation = true;
        let frag = fragment(&d);
        assert!(frag.starts_with("#design="), "{frag}");
        let back = design_in_fragment(&frag).expect("a design part").unwrap();
        assert_eq!(back, d);
        // Compressed: shorter than the TOML itself would be in base64.
        assert!(frag.len() < d.to_toml_string().len(), "{}", frag.len());
    }

    #[test]
    fn a_loaded_model_travels_inside_the_link() {
        let text = include_str!("../../assets/models/elastic_transport_derivatives.toml");
        let mut d = paper();
        d.model_name = "my_aircraft.toml".into();
        d.model_toml = Some(text.to_string());
        let back = decode(&encode(&d)).unwrap();
        assert_eq!(back, d);
        let model = back.model().unwrap();
        assert!(
            model.name.contains("stability-derivative"),
            "{}",
            model.name
        );
    }

    #[test]
    fn fragments_without_a_design_are_not_links() {
        assert!(design_in_fragment("").is_none());
        assert!(design_in_fragment("#").is_none());
        assert!(design_in_fragment("#section-2").is_none());
        assert!(design_in_fragment("#designer=x").is_none());
        let d = paper();
        let frag = format!("#tab=bode&{}", &fragment(&d)[1..]);
        assert_eq!(design_in_fragment(&frag).unwrap().unwrap(), d);
    }

    #[test]
    fn garbage_and_truncated_links_give_errors() {
        let link = encode(&paper());
        // Cut short (at every length, for the small links, at a sample for longer ones).
        for n in (0..link.len()).step_by(7) {
            let r = decode(&link[..n]);
            assert!(r.is_err(), "a link cut at {n} of {} decoded", link.len());
        }
        assert!(
            matches!(decode("AAAA"), Err(LinkError::Corrupt(_))),
            "{:?}",
            decode("AAAA")
        );
        assert!(matches!(
            decode("not a link!"),
            Err(LinkError::NotBase64(4))
        ));
        // Valid deflate of something that is not a design.
        let mut z = flate2::write::DeflateEncoder::new(Vec::new(), flate2::Compression::fast());
        z.write_all(b"model_name = 3").unwrap();
        let other = base64url_encode(&z.finish().unwrap());
        assert!(matches!(decode(&other), Err(LinkError::BadDesign(_))));
        // Not UTF-8.
        let mut z = flate2::write::DeflateEncoder::new(Vec::new(), flate2::Compression::fast());
        z.write_all(&[0xff, 0xfe, 0x00]).unwrap();
        let binary = base64url_encode(&z.finish().unwrap());
        assert_eq!(decode(&binary), Err(LinkError::NotUtf8));
        // A design naming a model that is neither shipped nor embedded.
        let mut d = paper();
        d.model_name = "nowhere.toml".into();
        assert!(matches!(decode(&encode(&d)), Err(LinkError::BadDesign(_))));
        // Every message reads as a sentence about the link.
        for e in [decode("x"), decode("AAAA"), decode(&binary)] {
            assert!(e.unwrap_err().to_string().starts_with("the link's design"));
        }
    }

    #[test]
    fn a_link_that_inflates_too_far_is_refused() {
        let mut z = flate2::write::DeflateEncoder::new(Vec::new(), flate2::Compression::best());
        let zeros = vec![b' '; 1 << 20];
        for _ in 0..5 {
            z.write_all(&zeros).unwrap();
        }
        let bomb = base64url_encode(&z.finish().unwrap());
        assert!(bomb.len() < 20_000, "{}", bomb.len());
        assert_eq!(decode(&bomb), Err(LinkError::TooLarge));
    }

    #[test]
    fn the_fragment_replaces_the_old_one() {
        assert_eq!(
            with_fragment("http://h/?testhooks#design=old", "#design=new"),
            "http://h/?testhooks#design=new"
        );
        assert_eq!(
            with_fragment("http://h/", "#design=a"),
            "http://h/#design=a"
        );
    }
}
