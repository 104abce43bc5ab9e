#![no_main]
// The entry lives in chiaro-io so the stable replay test runs the same code.
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = chiaro_io::fuzz_entry::obj_mtl(data);
});
