//! The robot description of a run and its chain: `--urdf FILE`, else the
//! latest message on `/robot_description` (std_msgs/msg/String, its `data`
//! the URDF), parsed by [`crate::chain::urdf`] and made into a [`Chain`]
//! through the analyzed joints.
//!
//! What cannot be read costs the chain and the URDF limits, not the
//! analysis: a description that is not well-formed, has a DTD, is larger
//! than [`MAX_DESCRIPTION_BYTES`] or does not decode is a warning naming
//! the topic and makes the result partial (as a damaged model attachment
//! does); one that reads but does not fit the joints (a joint not in it, a
//! branch, a mimic joint) is a warning only. A `--urdf` file that cannot be
//! read or parsed is an error.
//!
//! The size is checked before the bytes are read, as for `--urdf`: the
//! stream hands out a description above the limit without its data
//! ([`MessageFilter::max_data_bytes`]), so it is never copied (nor, in
//! sqlite3 and MCAP records outside chunks, read from the file).

use std::io::Read as _;
use std::path::Path;

use anyhow::{anyhow, bail, Context as _, Result};
use serde::Serialize;

use super::topics::schema_of;
use crate::cdr::{Extracted, Extractor};
use crate::chain::urdf::{self, Urdf, MAX_DESCRIPTION_BYTES};
use crate::chain::Chain;
use crate::ingest::{Log, MessageFilter};

/// The topic a robot description is read from.
pub const ROBOT_DESCRIPTION: &str = "/robot_description";

/// The chain analyzed (in `analyze --json` as `kinematics`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainInfo {
    /// Where the URDF came from: the topic, or the `--urdf` file.
    pub source: String,
    /// The robot's name in the URDF.
    pub robot: String,
    /// Root link: the frame of the tool-space results.
    pub root: String,
    /// Tip link: the tool point is its origin.
    pub tip: String,
    /// The moving joints of the chain, root to tip.
    pub chain_joints: Vec<String>,
    /// Whether the chain is planar (3 x n Jacobian) or spatial (6 x n).
    pub planar: bool,
}

/// A description read: the URDF and where it came from.
pub(super) struct Description {
    pub(super) urdf: Urdf,
    pub(super) source: String,
}

/// The `--urdf` file (an error when it cannot be used).
pub(super) fn from_file(path: &Path) -> Result<Description> {
    let shown = path.display().to_string();
    let file = std::fs::File::open(path).with_context(|| format!("--urdf {shown}"))?;
    let size = file.metadata().map(|m| m.len()).unwrap_or(0);
    if size > MAX_DESCRIPTION_BYTES as u64 {
        bail!("--urdf {shown}: {size} bytes, more than the {MAX_DESCRIPTION_BYTES} a robot description may have");
    }
    let mut text = String::new();
    file.take(MAX_DESCRIPTION_BYTES as u64 + 1)
        .read_to_string(&mut text)
        .with_context(|| format!("--urdf {shown}: not UTF-8 text"))?;
    let urdf = urdf::parse(&text).map_err(|e| anyhow!("--urdf {shown}: {e}"))?;
    Ok(Description {
        urdf,
        source: shown,
    })
}

/// The latest description on [`ROBOT_DESCRIPTION`], if the log has the
/// topic; problems go to `warnings`, and `partial` is set for unreadable ones.
pub(super) fn from_log(
    log: &Log,
    warnings: &mut Vec<String>,
    partial: &mut bool,
) -> Option<Description> {
    let topic = ROBOT_DESCRIPTION;
    let ch = log.channels.iter().find(|c| c.topic == topic)?;
    let mut fail = |w: String| {
        warnings.push(format!(
            "{topic}: {w}; analyzing without the URDF (no chain, no URDF limits)"
        ));
        *partial = true;
        None
    };
    let schema = match schema_of(log, ch) {
        Ok(s) => s,
        Err(e) => return fail(format!("{e:#}")),
    };
    let ex = match Extractor::new(&schema, &["data"]) {
        Ok(x) => x,
        Err(e) => {
            return fail(format!(
                "type {} has no string field data ({e})",
                schema.name()
            ))
        }
    };
    // The CDR header and string length around the text.
    let cap = MAX_DESCRIPTION_BYTES as u64 + 64;
    let mut stream = match log.messages(&MessageFilter::new().topic(topic).max_data_bytes(cap)) {
        Ok(s) => s,
        Err(e) => return fail(e.to_string()),
    };
    // The latest message: its text, or why it cannot be used.
    let mut latest: Option<std::result::Result<String, String>> = None;
    let mut out = Extracted::new();
    while let Some(m) = stream.next() {
        let Ok(m) = m else { continue };
        if m.channel.id != ch.id {
            continue;
        }
        latest = Some(if m.size > cap {
            Err(format!(
                "the latest robot description (log time {} ns) is {} bytes, more than the {} read",
                m.log_time_ns, m.size, MAX_DESCRIPTION_BYTES
            ))
        } else {
            match ex.extract(m.data, &mut out) {
                Ok(()) => match out.strings(0, m.data).next() {
                    Some(s) => Ok(s.into_owned()),
                    None => Err(format!(
                        "the message at log time {} ns has no data",
                        m.log_time_ns
                    )),
                },
                Err(e) => Err(format!(
                    "the message at log time {} ns does not decode: {e}",
                    m.log_time_ns
                )),
            }
        });
    }
    match latest? {
        Ok(text) => match urdf::parse(&text) {
            Ok(urdf) => Some(Description {
                urdf,
                source: topic.to_string(),
            }),
            Err(e) => fail(e),
        },
        Err(e) => fail(e),
    }
}

/// The chain of `d` through `joints` (to `tip`), or None with a warning
/// naming the joint or link that prevents it.
pub(super) fn chain_of(
    d: &Description,
    joints: &[String],
    tip: Option<&str>,
    warnings: &mut Vec<String>,
) -> Option<(Chain, ChainInfo)> {
    match Chain::build(&d.urdf, joints, tip) {
        Ok((chain, w)) => {
            warnings.extend(w.into_iter().map(|w| format!("{}: {w}", d.source)));
            let info = ChainInfo {
                source: d.source.clone(),
                robot: d.urdf.name.clone(),
                root: chain.root.clone(),
                tip: chain.tip.clone(),
                chain_joints: chain.joints.iter().map(|j| j.name.clone()).collect(),
                planar: chain.plane.is_some(),
            };
            Some((chain, info))
        }
        Err(e) => {
            warnings.push(format!(
                "{}: no kinematic chain ({e}); singularity proximity and tool-space error from the URDF not computed",
                d.source
            ));
            None
        }
    }
}
