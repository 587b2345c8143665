//! Reading recordings back: messages, summary, metadata with the `mcap`
//! crate, and a CDR decoder written here by hand (independent of
//! `pumalab::ros2`) for the fields the tests look at.

use std::collections::BTreeMap;

use mcap::Summary;

/// One message as read back.
#[derive(Debug, Clone, PartialEq)]
pub struct Msg {
    pub topic: String,
    pub schema: String,
    pub sequence: u32,
    pub log_time: u64,
    pub publish_time: u64,
    pub data: Vec<u8>,
}

/// Every message in file order, chunk CRCs checked.
pub fn messages(buf: &[u8]) -> Vec<Msg> {
    let stream =
        mcap::MessageStream::new_with_options(buf, mcap::read::Options::ValidateChunkCrcs.into())
            .expect("opening the MCAP");
    stream
        .map(|m| {
            let m = m.expect("reading a message");
            Msg {
                topic: m.channel.topic.clone(),
                schema: m
                    .channel
                    .schema
                    .as_ref()
                    .map(|s| s.name.clone())
                    .unwrap_or_default(),
                sequence: m.sequence,
                log_time: m.log_time,
                publish_time: m.publish_time,
                data: m.data.into_owned(),
            }
        })
        .collect()
}

pub fn on<'a>(msgs: &'a [Msg], topic: &'a str) -> impl Iterator<Item = &'a Msg> + 'a {
    msgs.iter().filter(move |m| m.topic == topic)
}

pub fn summary(buf: &[u8]) -> Summary {
    Summary::read(buf)
        .expect("reading the summary")
        .expect("the file has a summary")
}

/// The metadata record `name`, found through the summary's metadata index.
pub fn metadata(buf: &[u8], name: &str) -> BTreeMap<String, String> {
    let s = summary(buf);
    let idx = s
        .metadata_indexes
        .iter()
        .find(|i| i.name == name)
        .unwrap_or_else(|| panic!("no metadata record `{name}` in the summary's index"));
    mcap::read::metadata(buf, idx)
        .expect("reading the metadata record")
        .metadata
}

/// Message count per topic from the summary's statistics.
pub fn counts_by_topic(buf: &[u8]) -> BTreeMap<String, u64> {
    let s = summary(buf);
    let stats = s.stats.expect("statistics record");
    s.channels
        .values()
        .map(|c| {
            (
                c.topic.clone(),
                stats
                    .channel_message_counts
                    .get(&c.id)
                    .copied()
                    .unwrap_or(0),
            )
        })
        .collect()
}

pub fn json(v: &str) -> serde_json::Value {
    serde_json::from_str(v).unwrap_or_else(|e| panic!("`{v}` is not JSON: {e}"))
}

// ------------------------------------------------------- CDR, by hand (XCDR1)

/// A little-endian plain CDR (XCDR1) reader: a 4-byte encapsulation header,
/// then every primitive aligned to its size, counted from the end of that
/// header; strings are a u32 length including the NUL, then the bytes.
pub struct Cdr<'a> {
    b: &'a [u8],
    pos: usize,
}

impl<'a> Cdr<'a> {
    pub fn new(b: &'a [u8]) -> Cdr<'a> {
        assert_eq!(
            &b[..4],
            &[0, 1, 0, 0],
            "encapsulation header: CDR_LE, options 0"
        );
        Cdr { b, pos: 4 }
    }
    pub fn align(&mut self, n: usize) {
        let rel = self.pos - 4;
        self.pos += (n - rel % n) % n;
    }
    pub fn take(&mut self, n: usize) -> &'a [u8] {
        let s = &self.b[self.pos..self.pos + n];
        self.pos += n;
        s
    }
    pub fn u32(&mut self) -> u32 {
        self.align(4);
        u32::from_le_bytes(self.take(4).try_into().unwrap())
    }
    pub fn i32(&mut self) -> i32 {
        self.align(4);
        i32::from_le_bytes(self.take(4).try_into().unwrap())
    }
    pub fn f64(&mut self) -> f64 {
        self.align(8);
        f64::from_le_bytes(self.take(8).try_into().unwrap())
    }
    pub fn string(&mut self) -> String {
        let n = self.u32() as usize;
        let s = self.take(n);
        assert_eq!(s.last(), Some(&0), "strings end in NUL");
        String::from_utf8(s[..n - 1].to_vec()).expect("UTF-8 string")
    }
    /// builtin_interfaces/Time as ns.
    pub fn time_ns(&mut self) -> u64 {
        let sec = self.i32();
        let nanosec = self.u32();
        assert!(nanosec < 1_000_000_000, "nanosec {nanosec} out of range");
        sec as u64 * 1_000_000_000 + nanosec as u64
    }
    pub fn f64_seq(&mut self) -> Vec<f64> {
        let n = self.u32() as usize;
        (0..n).map(|_| self.f64()).collect()
    }
    pub fn string_seq(&mut self) -> Vec<String> {
        let n = self.u32() as usize;
        (0..n).map(|_| self.string()).collect()
    }
    pub fn done(&self) -> bool {
        self.pos == self.b.len()
    }
}

/// sensor_msgs/JointState: (stamp ns, frame_id, name, position, velocity, effort).
pub type JointStateFields = (u64, String, Vec<String>, Vec<f64>, Vec<f64>, Vec<f64>);

pub fn decode_joint_state(data: &[u8]) -> JointStateFields {
    let mut c = Cdr::new(data);
    let out = (
        c.time_ns(),
        c.string(),
        c.string_seq(),
        c.f64_seq(),
        c.f64_seq(),
        c.f64_seq(),
    );
    assert!(
        c.done(),
        "{} bytes left after the JointState",
        data.len() - c.pos
    );
    out
}

/// Every header stamp a message holds, ns: the one header of the stamped
/// types, each transform's of a TFMessage, the clock of a Clock; none for
/// a std_msgs/String.
pub fn stamps(m: &Msg) -> Vec<u64> {
    let mut c = Cdr::new(&m.data);
    match m.schema.as_str() {
        "tf2_msgs/msg/TFMessage" => {
            let n = c.u32();
            let mut out = Vec::new();
            for _ in 0..n {
                out.push(c.time_ns());
                let (_parent, _child) = (c.string(), c.string());
                for _ in 0..7 {
                    c.f64();
                }
            }
            assert!(c.done(), "{}: bytes left after the TFMessage", m.topic);
            out
        }
        "std_msgs/msg/String" => {
            c.string();
            assert!(c.done(), "{}: bytes left after the String", m.topic);
            vec![]
        }
        // Header (or the Clock's Time) comes first in all the others.
        _ => vec![c.time_ns()],
    }
}
