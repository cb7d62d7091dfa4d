//! The OBJ loader on arbitrary bytes (written to a file, as the tool reads it).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("fuzz.obj");
    std::fs::write(&path, data).expect("write");
    let _ = ratmotion::load(&path);
});
