//! Any bytes, cut anywhere, through the tokio codec and the blocking reader: no panic, the two
//! agree, and no frame exceeds the maximum.
#![no_main]

use bytes::BytesMut;
use libfuzzer_sys::fuzz_target;
use sexp::{FrameCodec, FrameReader};
use tokio_util::codec::Decoder;

const MAX: usize = 4096;

fuzz_target!(|data: &[u8]| {
    let Some((&cut, wire)) = data.split_first() else {
        return;
    };
    let cut = (cut as usize).min(wire.len());
    let mut codec = FrameCodec::with_max_frame(MAX);
    let mut buf = BytesMut::new();
    let mut from_codec = Vec::new();
    'feed: for part in [&wire[..cut], &wire[cut..]] {
        buf.extend_from_slice(part);
        loop {
            match codec.decode(&mut buf) {
                Ok(Some(frame)) => {
                    assert!(frame.len() <= MAX);
                    from_codec.push(frame.to_vec());
                }
                Ok(None) => break,
                Err(_) => break 'feed,
            }
        }
    }
    let mut reader = FrameReader::with_max_frame(wire, MAX);
    let mut from_reader = Vec::new();
    while let Ok(Some(frame)) = reader.read_frame() {
        from_reader.push(frame.to_vec());
    }
    assert_eq!(from_codec, from_reader);
});
