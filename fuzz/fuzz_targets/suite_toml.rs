#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| mia_fuzz::run(
    mia_fuzz::Loader::from_name("suite_toml").unwrap(),
    data
));
