//! Platform services for the app: opening and saving files.
//!
//! The same two functions work natively and in the browser, and neither ever blocks the UI
//! thread:
//!
//! | | native | browser (wasm32) |
//! |---|---|---|
//! | [`pick_file`] | the desktop's file dialog (XDG desktop portal, zenity as fallback, through `rfd`), run on its own thread | a hidden `<input type=file>`: the browser's upload dialog, read with `Blob.arrayBuffer()` |
//! | [`save_file`] | written straight into the working directory, never over an existing file (`name.png`, `name-2.png`, …), like a browser download | a download: a Blob URL clicked through an `<a download>` |
//!
//! Native saving deliberately does not open a dialog: [`save_file`] answers at once with where
//! the file went, so the UI can show it.

use std::sync::mpsc::Receiver;

/// A file the user picked: (file name, contents), or why there is none (cancelled, unreadable).
pub type PickedFile = Result<(String, Vec<u8>), String>;

/// Asks the user for a file (native dialog or browser upload); the result arrives on the
/// receiver (never blocks the UI thread). `extensions` are without dots (`["toml", "json"]`);
/// an empty list allows any file.
pub fn pick_file(title: &str, extensions: &[&str]) -> Receiver<PickedFile> {
    let (tx, rx) = std::sync::mpsc::channel();
    imp::pick_file(title, extensions, tx);
    rx
}

/// Whether [`pick_file`] can show a dialog here: `Err` with the reason, said at once, when it
/// cannot. Natively on Linux and the BSDs `rfd` needs the XDG desktop portal (on the D-Bus
/// session bus) or `zenity`; without either the dialog call used to fail only after 5–9 s.
/// Elsewhere (Windows, macOS, the browser's upload dialog) there always is one.
pub fn file_dialog_available() -> Result<(), String> {
    imp::file_dialog_available()
}

/// Saves bytes under a suggested name (native: into the working directory; browser: a
/// download). Returns where it went, or an error. Only the final component of
/// `suggested_name` is used, so a name can never point outside the target folder.
pub fn save_file(suggested_name: &str, bytes: Vec<u8>) -> Result<String, String> {
    imp::save_file(&safe_file_name(suggested_name), bytes)
}

/// The file-name part of `name` with path separators and control characters removed
/// (`"../a/b.png"` → `"b.png"`); `"aeroservo-export"` if nothing usable is left.
fn safe_file_name(name: &str) -> String {
    let last = name.rsplit(['/', '\\']).next().unwrap_or_default();
    let cleaned: String = last
        .chars()
        .filter(|c| !c.is_control() && !matches!(c, ':' | '*' | '?' | '"' | '<' | '>' | '|'))
        .collect();
    let cleaned = cleaned.trim().trim_start_matches('.').to_string();
    if cleaned.is_empty() {
        "aeroservo-export".to_string()
    } else {
        cleaned
    }
}

/// Normalised extensions: no leading dots, no empty entries, no NULs.
fn clean_extensions(extensions: &[&str]) -> Vec<String> {
    extensions
        .iter()
        .map(|e| e.trim().trim_start_matches('.').replace('\0', ""))
        .filter(|e| !e.is_empty())
        .collect()
}

#[cfg(not(target_arch = "wasm32"))]
mod imp {
    use super::{clean_extensions, PickedFile};
    use std::io::Write as _;
    use std::path::{Path, PathBuf};
    use std::sync::mpsc::Sender;

    pub(super) fn file_dialog_available() -> Result<(), String> {
        // Windows and macOS always have their own dialogs.
        if !cfg!(any(
            target_os = "linux",
            target_os = "freebsd",
            target_os = "openbsd",
            target_os = "netbsd",
            target_os = "dragonfly"
        )) {
            return Ok(());
        }
        let on_path = |exe: &str| {
            std::env::var_os("PATH")
                .is_some_and(|p| std::env::split_paths(&p).any(|d| d.join(exe).is_file()))
        };
        if on_path("zenity") {
            return Ok(());
        }
        let bus = std::env::var_os("DBUS_SESSION_BUS_ADDRESS").is_some_and(|a| !a.is_empty());
        let data_dirs = std::env::var("XDG_DATA_DIRS")
            .unwrap_or_else(|_| "/usr/local/share:/usr/share".to_string());
        let portal = std::env::split_paths(&data_dirs).any(|d| {
            d.join("dbus-1/services/org.freedesktop.portal.Desktop.service")
                .is_file()
        });
        match (bus, portal) {
            (true, true) => Ok(()),
            (false, _) => Err(
                "no file dialog here: no D-Bus session (for the XDG desktop portal) and no \
                 zenity; type the file's path below, or drop the file on the window"
                    .to_string(),
            ),
            (true, false) => Err(
                "no file dialog here: neither xdg-desktop-portal nor zenity is installed; \
                 type the file's path below, or drop the file on the window"
                    .to_string(),
            ),
        }
    }

    pub(super) fn pick_file(title: &str, extensions: &[&str], tx: Sender<PickedFile>) {
        let title = title.replace('\0', "");
        let extensions = clean_extensions(extensions);
        let tx_on_failure = tx.clone();
        let spawned = std::thread::Builder::new()
            .name("file-dialog".into())
            .spawn(move || {
                let mut dialog = rfd::FileDialog::new().set_title(&title);
                if !extensions.is_empty() {
                    let label = extensions.join(", ");
                    dialog = dialog.add_filter(label, &extensions);
                }
                let picked = match dialog.pick_file() {
                    Some(path) => read_picked(&path),
                    None => Err(
                        "no file chosen (dialog cancelled, or no file dialog available: \
                         it needs xdg-desktop-portal or zenity)"
                            .to_string(),
                    ),
                };
                // The receiver may be gone (the UI stopped waiting): nothing to do then.
                let _ = tx.send(picked);
            });
        if let Err(e) = spawned {
            let _ = tx_on_failure.send(Err(format!("could not start the file dialog: {e}")));
        }
    }

    fn read_picked(path: &Path) -> PickedFile {
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| path.display().to_string());
        std::fs::read(path)
            .map(|bytes| (name, bytes))
            .map_err(|e| format!("could not read {}: {e}", path.display()))
    }

    pub(super) fn save_file(name: &str, bytes: Vec<u8>) -> Result<String, String> {
        let dir = std::env::current_dir()
            .map_err(|e| format!("no working directory to save {name} in: {e}"))?;
        save_in(&dir, name, &bytes)
    }

    /// Writes `bytes` as `dir/name`, or `dir/stem-N.ext` when that exists.
    pub(super) fn save_in(dir: &Path, name: &str, bytes: &[u8]) -> Result<String, String> {
        let (stem, ext) = match name.rfind('.') {
            Some(i) if i > 0 => (&name[..i], &name[i..]),
            _ => (name, ""),
        };
        for n in 1..10_000u32 {
            let candidate: PathBuf = if n == 1 {
                dir.join(name)
            } else {
                dir.join(format!("{stem}-{n}{ext}"))
            };
            // `create_new` never overwrites, even if another process races us.
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&candidate)
            {
                Ok(mut file) => {
                    return file
                        .write_all(bytes)
                        .and_then(|()| file.sync_all())
                        .map(|()| candidate.display().to_string())
                        .map_err(|e| format!("could not write {}: {e}", candidate.display()));
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(format!("could not create {}: {e}", candidate.display())),
            }
        }
        Err(format!(
            "too many files named like {name} in {}",
            dir.display()
        ))
    }
}

#[cfg(target_arch = "wasm32")]
mod imp {
    use super::{clean_extensions, PickedFile};

    pub(super) fn file_dialog_available() -> Result<(), String> {
        Ok(())
    }
    use std::cell::RefCell;
    use std::rc::Rc;
    use std::sync::mpsc::Sender;
    use wasm_bindgen::closure::Closure;
    use wasm_bindgen::{JsCast as _, JsValue};

    fn js_error(context: &str, err: JsValue) -> String {
        let detail = err
            .as_string()
            .or_else(|| {
                js_sys::Reflect::get(&err, &"message".into())
                    .ok()
                    .and_then(|m| m.as_string())
            })
            .unwrap_or_else(|| format!("{err:?}"));
        format!("{context}: {detail}")
    }

    /// The `accept` attribute for `extensions`: `.toml,.json`.
    fn accept(extensions: &[String]) -> String {
        extensions
            .iter()
            .map(|e| format!(".{e}"))
            .collect::<Vec<_>>()
            .join(",")
    }

    pub(super) fn pick_file(title: &str, extensions: &[&str], tx: Sender<PickedFile>) {
        if let Err(e) = open_upload(title, &clean_extensions(extensions), tx.clone()) {
            let _ = tx.send(Err(e));
        }
    }

    fn open_upload(
        title: &str,
        extensions: &[String],
        tx: Sender<PickedFile>,
    ) -> Result<(), String> {
        let document = web_sys::window()
            .and_then(|w| w.document())
            .ok_or("no document")?;
        let body = document.body().ok_or("no document body")?;
        let input: web_sys::HtmlInputElement = document
            .create_element("input")
            .map_err(|e| js_error("creating the upload input", e))?
            .dyn_into()
            .map_err(|_| "the upload element is not an <input>".to_string())?;
        input.set_type("file");
        input.set_multiple(false);
        if !extensions.is_empty() {
            input.set_accept(&accept(extensions));
        }
        input.set_title(title);
        let _ = input.style().set_property("display", "none");
        body.append_child(&input)
            .map_err(|e| js_error("adding the upload input", e))?;

        // Whichever of `change` / `cancel` fires first answers; the other finds `None`.
        let tx = Rc::new(RefCell::new(Some(tx)));
        let on_change = {
            let tx = Rc::clone(&tx);
            let input = input.clone();
            Closure::<dyn FnMut()>::new(move || {
                let Some(tx) = tx.borrow_mut().take() else {
                    return;
                };
                let file = input.files().and_then(|files| files.get(0));
                input.remove();
                let Some(file) = file else {
                    let _ = tx.send(Err("no file chosen".to_string()));
                    return;
                };
                wasm_bindgen_futures::spawn_local(async move {
                    let name = file.name();
                    let read = wasm_bindgen_futures::JsFuture::from(file.array_buffer())
                        .await
                        .map(|buf| js_sys::Uint8Array::new(&buf).to_vec())
                        .map_err(|e| js_error(&format!("could not read {name}"), e));
                    let _ = tx.send(read.map(|bytes| (name, bytes)));
                });
            })
        };
        let on_cancel = {
            let tx = Rc::clone(&tx);
            let input = input.clone();
            Closure::<dyn FnMut()>::new(move || {
                if let Some(tx) = tx.borrow_mut().take() {
                    input.remove();
                    let _ = tx.send(Err("no file chosen (upload cancelled)".to_string()));
                }
            })
        };
        input
            .add_event_listener_with_callback("change", on_change.as_ref().unchecked_ref())
            .map_err(|e| js_error("listening for the upload", e))?;
        input
            .add_event_listener_with_callback("cancel", on_cancel.as_ref().unchecked_ref())
            .map_err(|e| js_error("listening for the upload", e))?;
        // The listeners live as long as the page; one small pair per upload.
        on_change.forget();
        on_cancel.forget();
        input.click();
        Ok(())
    }

    fn mime_type(name: &str) -> &'static str {
        let ext = name
            .rsplit('.')
            .next()
            .unwrap_or_default()
            .to_ascii_lowercase();
        match ext.as_str() {
            "png" => "image/png",
            "svg" => "image/svg+xml",
            "json" => "application/json",
            "toml" => "application/toml",
            "csv" => "text/csv",
            "txt" | "md" => "text/plain",
            _ => "application/octet-stream",
        }
    }

    pub(super) fn save_file(name: &str, bytes: Vec<u8>) -> Result<String, String> {
        let window = web_sys::window().ok_or("no window")?;
        let document = window.document().ok_or("no document")?;
        let body = document.body().ok_or("no document body")?;

        let parts = js_sys::Array::of1(&js_sys::Uint8Array::from(bytes.as_slice()));
        let options = web_sys::BlobPropertyBag::new();
        options.set_type(mime_type(name));
        let blob = web_sys::Blob::new_with_u8_array_sequence_and_options(&parts, &options)
            .map_err(|e| js_error("creating the download", e))?;
        let url = web_sys::Url::create_object_url_with_blob(&blob)
            .map_err(|e| js_error("creating the download URL", e))?;

        let anchor: web_sys::HtmlAnchorElement = document
            .create_element("a")
            .map_err(|e| js_error("creating the download link", e))?
            .dyn_into()
            .map_err(|_| "the download element is not an <a>".to_string())?;
        anchor.set_href(&url);
        anchor.set_download(name);
        let _ = anchor.style().set_property("display", "none");
        body.append_child(&anchor)
            .map_err(|e| js_error("adding the download link", e))?;
        anchor.click();
        anchor.remove();

        // Revoke the URL once the browser has started the download.
        let revoke = Closure::once_into_js(move || {
            let _ = web_sys::Url::revoke_object_url(&url);
        });
        let _ = window
            .set_timeout_with_callback_and_timeout_and_arguments_0(revoke.unchecked_ref(), 10_000);
        Ok(format!("downloaded {name}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_names_stay_inside_the_folder() {
        assert_eq!(safe_file_name("../../etc/passwd"), "passwd");
        assert_eq!(safe_file_name("a\\b\\view.png"), "view.png");
        assert_eq!(safe_file_name(".hidden"), "hidden");
        assert_eq!(safe_file_name(""), "aeroservo-export");
        assert_eq!(safe_file_name("dir/"), "aeroservo-export");
        assert_eq!(safe_file_name("root\0locus?.png"), "rootlocus.png");
    }

    #[test]
    fn extensions_are_normalised() {
        assert_eq!(
            clean_extensions(&[".toml", "json", "", " png "]),
            ["toml", "json", "png"]
        );
    }

    #[cfg(not(target_arch = "wasm32"))]
    #[test]
    fn native_save_never_overwrites() {
        let dir = std::env::temp_dir().join(format!("aeroservo-save-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let a = imp::save_in(&dir, "view.png", &[1]).unwrap();
        let b = imp::save_in(&dir, "view.png", &[2]).unwrap();
        assert!(a.ends_with("view.png"), "{a}");
        assert!(b.ends_with("view-2.png"), "{b}");
        assert_eq!(std::fs::read(&a).unwrap(), [1]);
        assert_eq!(std::fs::read(&b).unwrap(), [2]);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
