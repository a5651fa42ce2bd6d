//! Platform services for the app: file open/save natively, upload/download in the browser
//! (placeholder; being built).

use std::sync::mpsc::Receiver;

/// A file the user picked: (file name, contents).
pub type PickedFile = Result<(String, Vec<u8>), String>;

/// Asks the user for a file (native dialog or browser upload); the result arrives on the
/// receiver (never blocks the UI thread).
pub fn pick_file(_title: &str, _extensions: &[&str]) -> Receiver<PickedFile> {
    let (tx, rx) = std::sync::mpsc::channel();
    let _ = tx.send(Err("file dialogs are not available yet".to_string()));
    rx
}

/// Saves bytes under a suggested name (native: a save dialog or the working directory;
/// browser: a download). Returns where it went, or an error.
pub fn save_file(suggested_name: &str, _bytes: Vec<u8>) -> Result<String, String> {
    Err(format!("saving {suggested_name} is not available yet"))
}
