//! What a recording holds: a ROS 2 bag (CDR, ros2msg, QoS, rosbag2
//! metadata), its inputs as attachments, a full summary, and stamps that
//! are the start time plus simulation time.

use std::collections::BTreeMap;

use mcap::records::Record;

use crate::harness::Dir;
use crate::read::*;
use crate::{START_NS, START_S};
#[test]
fn every_channel_is_a_ros2_cdr_channel_with_qos_and_the_file_carries_its_inputs() {
    let d = Dir::new();
    d.record(&[
        "proj2_tuned",
        "-o",
        "run.mcap",
        "--quiet",
        "--start-time",
        START_S,
        "--set",
        "duration=2",
    ])
    .ok();
    let buf = d.read("run.mcap");

    // Data section, linearly: header, chunks, metadata, attachments.
    let mut header = None;
    let (mut chunks, mut data_schemas, mut data_channels) =
        (Vec::new(), BTreeMap::new(), BTreeMap::new());
    let mut metadata_names = Vec::new();
    let mut attachments = BTreeMap::new();
    let mut in_summary = false;
    let (mut summary_schemas, mut summary_channels) = (BTreeMap::new(), BTreeMap::new());
    let mut stats = None;
    for rec in mcap::read::LinearReader::new(&buf).expect("linear reader") {
        match rec.expect("reading a record") {
            Record::Header(h) => header = Some(h),
            Record::Chunk { header, data } => {
                assert!(!in_summary);
                // Chunks hold the schemas and channels too: read them.
                for r in mcap::read::ChunkReader::new(header.clone(), &data).expect("chunk reader")
                {
                    match r.expect("reading a chunk record") {
                        Record::Schema { header, data } => {
                            data_schemas.insert(
                                header.id,
                                (header.name, header.encoding, data.into_owned()),
                            );
                        }
                        Record::Channel(c) => {
                            data_channels.insert(c.id, c);
                        }
                        _ => {}
                    }
                }
                chunks.push(header);
            }
            Record::Schema { header, data } if !in_summary => {
                data_schemas.insert(header.id, (header.name, header.encoding, data.into_owned()));
            }
            Record::Channel(c) if !in_summary => {
                data_channels.insert(c.id, c);
            }
            Record::Schema { header, data } => {
                summary_schemas
                    .insert(header.id, (header.name, header.encoding, data.into_owned()));
            }
            Record::Channel(c) => {
                summary_channels.insert(c.id, c);
            }
            Record::Metadata(m) => metadata_names.push(m.name),
            Record::Attachment { header, data, .. } => {
                attachments.insert(header.name.clone(), (header, data.into_owned()));
            }
            Record::DataEnd(e) => {
                assert_ne!(e.data_section_crc, 0, "data section CRC");
                in_summary = true;
            }
            Record::Statistics(s) => stats = Some(s),
            _ => {}
        }
    }
    let header = header.expect("header record");
    assert_eq!(header.profile, "ros2");
    assert!(
        header.library.starts_with("pumalab "),
        "library `{}`",
        header.library
    );

    assert!(chunks.len() >= 2, "{} chunks", chunks.len());
    for c in &chunks {
        assert_eq!(c.compression, "zstd");
        assert_ne!(c.uncompressed_crc, 0, "chunk CRC");
    }

    let topics = [
        "/joint_states",
        "/joint_reference",
        "/joint_actual",
        "/ee_pose",
        "/ee_pose_desired",
        "/ee_twist",
        "/ee_twist_desired",
        "/tf",
        "/tf_static",
        "/clock",
        "/robot_description",
    ];
    let mut found: Vec<&str> = data_channels.values().map(|c| c.topic.as_str()).collect();
    found.sort();
    let mut want = topics.to_vec();
    want.sort();
    assert_eq!(found, want, "topics");
    for c in data_channels.values() {
        assert_eq!(c.message_encoding, "cdr", "{}", c.topic);
        let (name, encoding, text) = data_schemas
            .get(&c.schema_id)
            .unwrap_or_else(|| panic!("{}: schema {} missing", c.topic, c.schema_id));
        assert_eq!(encoding, "ros2msg", "{}", c.topic);
        assert!(name.contains("/msg/"), "{}: schema name `{name}`", c.topic);
        assert!(!text.is_empty(), "{}: empty schema", c.topic);
        let qos = c
            .metadata
            .get("offered_qos_profiles")
            .unwrap_or_else(|| panic!("{}: no offered_qos_profiles", c.topic));
        let durability = qos
            .lines()
            .find_map(|l| l.trim().strip_prefix("durability: "))
            .unwrap_or_else(|| panic!("{}: no durability in {qos}", c.topic));
        let latched = ["/tf_static", "/robot_description"].contains(&c.topic.as_str());
        let want = if latched { "1" } else { "2" };
        assert_eq!(
            durability, want,
            "{}: durability (1 transient local, 2 volatile)",
            c.topic
        );
    }

    // The summary repeats every schema and channel.
    assert_eq!(summary_schemas, data_schemas, "schemas in the summary");
    assert_eq!(summary_channels, data_channels, "channels in the summary");
    let stats = stats.expect("statistics record");
    let msgs = messages(&buf);
    assert_eq!(stats.message_count, msgs.len() as u64);
    assert_eq!(stats.chunk_count as usize, chunks.len());
    assert_eq!(stats.channel_count as usize, data_channels.len());
    assert_eq!(stats.schema_count as usize, data_schemas.len());
    assert_eq!(stats.attachment_count, 2);
    assert_eq!(stats.metadata_count as usize, metadata_names.len());
    assert_eq!(stats.message_start_time, START_NS);
    assert_eq!(stats.message_end_time, START_NS + 2_000_000_000);
    let s = summary(&buf);
    assert_eq!(s.chunk_indexes.len(), chunks.len());
    assert_eq!(s.attachment_indexes.len(), 2);
    assert_eq!(s.metadata_indexes.len(), metadata_names.len());

    metadata_names.sort();
    assert_eq!(metadata_names, ["pumalab", "rosbag2"]);
    let rosbag2 = metadata(&buf, "rosbag2");
    assert!(
        rosbag2.get("ROS_DISTRO").is_some_and(|d| !d.is_empty()),
        "rosbag2 metadata: {rosbag2:?}"
    );

    let text = |name: &str| {
        let (h, data) = attachments
            .get(name)
            .unwrap_or_else(|| panic!("no attachment {name}"));
        assert_eq!(h.media_type, "application/toml", "{name}");
        assert_eq!(h.log_time, START_NS, "{name}");
        String::from_utf8(data.clone()).expect("UTF-8 TOML")
    };
    let scenario = pumalab::scenario::Scenario::from_toml_str(
        &text("scenario.toml"),
        "scenario.toml",
        None,
        &[],
    )
    .expect("scenario.toml loads back");
    assert_eq!(scenario.name, "proj2_tuned");
    assert_eq!(
        scenario.duration_s, 2.0,
        "scenario.toml holds the scenario as run, with --set applied"
    );
    let model = pumalab::model::Model::from_toml_str(&text("model.toml"), "model.toml")
        .expect("model.toml loads back");
    assert_eq!(
        model, scenario.model,
        "the model attachment is the scenario's model"
    );
}

#[test]
fn every_stamp_and_log_time_is_the_start_time_plus_simulation_time() {
    let d = Dir::new();
    d.record(&[
        "proj2_tuned",
        "-o",
        "run.mcap",
        "--quiet",
        "--start-time",
        START_S,
        "--set",
        "duration=2",
    ])
    .ok();
    let msgs = messages(&d.read("run.mcap"));
    let js: Vec<&Msg> = on(&msgs, "/joint_states").collect();
    assert_eq!(js.len(), 2001);
    for (k, m) in js.iter().enumerate() {
        let want = START_NS + k as u64 * 1_000_000;
        let stamp = decode_joint_state(&m.data).0;
        assert_eq!(
            (stamp, m.log_time, m.publish_time),
            (want, want, want),
            "/joint_states #{k}: (header stamp, log_time, publish_time)"
        );
        assert_eq!(m.sequence, k as u32 + 1, "/joint_states #{k}: sequence");
    }
    let mut last: BTreeMap<&str, u64> = BTreeMap::new();
    for m in &msgs {
        assert_eq!(m.publish_time, m.log_time, "{}: publish_time", m.topic);
        assert!(
            m.log_time >= START_NS && (m.log_time - START_NS) % 1_000_000 == 0,
            "{}: log_time {} is not start + k ms",
            m.topic,
            m.log_time
        );
        for s in stamps(m) {
            assert_eq!(
                s, m.log_time,
                "{} #{}: header stamp vs log_time",
                m.topic, m.sequence
            );
        }
        if let Some(prev) = last.insert(m.topic.as_str(), m.log_time) {
            assert!(m.log_time > prev, "{}: log times not increasing", m.topic);
        }
    }
    assert_eq!(
        on(&msgs, "/tf_static")
            .map(|m| m.log_time)
            .collect::<Vec<_>>(),
        [START_NS]
    );
    assert_eq!(
        on(&msgs, "/robot_description")
            .map(|m| m.log_time)
            .collect::<Vec<_>>(),
        [START_NS]
    );
    let tf: Vec<u64> = on(&msgs, "/tf").map(|m| m.log_time).collect();
    assert_eq!(
        tf,
        (0..=100)
            .map(|k| START_NS + k * 20_000_000)
            .collect::<Vec<_>>(),
        "/tf at 50 Hz"
    );
    let clock: Vec<u64> = on(&msgs, "/clock").map(|m| stamps(m)[0]).collect();
    assert_eq!(
        clock,
        (0..=200)
            .map(|k| START_NS + k * 10_000_000)
            .collect::<Vec<_>>(),
        "/clock at 100 Hz"
    );
}
