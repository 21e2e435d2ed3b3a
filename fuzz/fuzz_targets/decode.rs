//! Any bytes, in any chunking, through the whole stream decoder in both API modes: never a
//! panic, never more than one candidate held back, every byte counted.
#![no_main]

use libfuzzer_sys::fuzz_target;
use pns_station::protocol::Decoder;
use pns_station::protocol::xbee::{ApiMode, MAX_CANDIDATE_WIRE_BYTES};

fuzz_target!(|input: &[u8]| {
    let Some((&chunk, bytes)) = input.split_first() else {
        return;
    };
    let chunk = usize::from(chunk).max(1);
    for mode in [ApiMode::Unescaped, ApiMode::Escaped] {
        let mut dec = Decoder::new(mode);
        for c in bytes.chunks(chunk) {
            dec.push(c);
            while dec.next_event().is_some() {}
            assert!(dec.buffered() <= MAX_CANDIDATE_WIRE_BYTES);
        }
        dec.finish();
        while dec.next_event().is_some() {}
        assert_eq!(dec.frame_stats().bytes, bytes.len() as u64);
    }
});
