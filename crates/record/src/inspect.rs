//! Reading recordings back: what a file holds, by rerun's own decoder and the mcap reader.

use std::collections::BTreeMap;
use std::path::Path;

use crate::RecordError;

/// What an .rrd holds.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RrdSummary {
    /// Rows logged, by entity path.
    pub rows: BTreeMap<String, usize>,
    /// Static rows, by entity path.
    pub static_rows: BTreeMap<String, usize>,
    /// Timelines met, with the rows logged on each.
    pub timelines: BTreeMap<String, usize>,
    /// Footers (RRD manifests) read: 1 for a complete file from one recording.
    pub footers: usize,
}

fn incomplete(path: &Path, reason: impl Into<String>) -> RecordError {
    RecordError::Incomplete { path: path.to_owned(), reason: reason.into() }
}

/// Decodes the .rrd at `path` with rerun's decoder.
///
/// # Errors
/// [`RecordError::Incomplete`] when it does not decode, holds no data or has no footer.
pub fn rrd(path: &Path) -> Result<RrdSummary, RecordError> {
    use re_log_encoding::DecoderApp;
    use rerun::log::{Chunk, LogMsg};

    let file = std::fs::File::open(path)
        .map_err(|source| RecordError::Io { path: path.to_owned(), source })?;
    let mut messages = DecoderApp::decode_eager(std::io::BufReader::new(file))
        .map_err(|e| incomplete(path, format!("not an .rrd: {e}")))?;
    let mut out = RrdSummary::default();
    for msg in messages.by_ref() {
        let msg = msg.map_err(|e| incomplete(path, format!("cannot decode: {e}")))?;
        let LogMsg::ArrowMsg(_, arrow) = msg else { continue };
        let chunk = Chunk::from_arrow_msg(&arrow)
            .map_err(|e| incomplete(path, format!("bad chunk: {e}")))?;
        let entity = chunk.entity_path().to_string();
        let rows = chunk.num_rows();
        if chunk.is_static() {
            *out.static_rows.entry(entity.clone()).or_default() += rows;
        }
        *out.rows.entry(entity).or_default() += rows;
        for name in chunk.timelines().keys() {
            *out.timelines.entry(name.to_string()).or_default() += rows;
        }
    }
    out.footers =
        messages.rrd_manifests().map_err(|e| incomplete(path, format!("bad footer: {e}")))?.len();
    if out.rows.is_empty() {
        return Err(incomplete(path, "no data"));
    }
    if out.footers == 0 {
        return Err(incomplete(path, "no footer"));
    }
    Ok(out)
}

/// One channel of an MCAP file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct McapChannel {
    /// Schema name, e.g. `foxglove.SceneUpdate`.
    pub schema: String,
    /// Schema encoding, e.g. `jsonschema`.
    pub schema_encoding: String,
    /// Message encoding, e.g. `json`.
    pub message_encoding: String,
    /// Messages, as counted while reading them.
    pub messages: u64,
    /// Messages, as the summary's statistics give them.
    pub summary_messages: u64,
}

/// What an MCAP file holds.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct McapSummary {
    /// Channels by topic.
    pub channels: BTreeMap<String, McapChannel>,
    /// Chunk compressions met (`zstd`, ...).
    pub compressions: Vec<String>,
    /// Chunk indexes in the summary.
    pub chunk_indexes: usize,
    /// Whether every message's log time is at least that of the one before.
    pub log_time_ordered: bool,
}

/// Reads the MCAP file at `path` whole: summary, indexes and every message, each message
/// handed to `on_message` as (topic, schema data, message data, log time ns).
///
/// # Errors
/// [`RecordError::Incomplete`] when it does not read, or has no summary.
pub fn mcap(
    path: &Path,
    mut on_message: impl FnMut(&str, &[u8], &[u8], u64),
) -> Result<McapSummary, RecordError> {
    let bytes =
        std::fs::read(path).map_err(|source| RecordError::Io { path: path.to_owned(), source })?;
    let bad = |e: mcap::McapError| incomplete(path, e.to_string());
    let summary =
        mcap::Summary::read(&bytes).map_err(bad)?.ok_or_else(|| incomplete(path, "no summary"))?;
    let stats = summary.stats.clone().ok_or_else(|| incomplete(path, "no statistics"))?;
    let mut channels = BTreeMap::new();
    for (id, ch) in &summary.channels {
        let schema =
            ch.schema.as_ref().ok_or_else(|| incomplete(path, "channel without schema"))?;
        channels.insert(
            ch.topic.clone(),
            McapChannel {
                schema: schema.name.clone(),
                schema_encoding: schema.encoding.clone(),
                message_encoding: ch.message_encoding.clone(),
                messages: 0,
                summary_messages: stats.channel_message_counts.get(id).copied().unwrap_or(0),
            },
        );
    }
    let mut compressions: Vec<String> =
        summary.chunk_indexes.iter().map(|c| c.compression.clone()).collect();
    compressions.sort();
    compressions.dedup();
    let mut last = 0;
    let mut ordered = true;
    for msg in mcap::MessageStream::new(&bytes).map_err(bad)? {
        let msg = msg.map_err(bad)?;
        let topic = msg.channel.topic.as_str();
        let schema = msg.channel.schema.as_ref().map_or(&[][..], |s| &s.data[..]);
        on_message(topic, schema, &msg.data, msg.log_time);
        if let Some(c) = channels.get_mut(topic) {
            c.messages += 1;
        }
        ordered &= msg.log_time >= last;
        last = msg.log_time;
    }
    Ok(McapSummary {
        channels,
        compressions,
        chunk_indexes: summary.chunk_indexes.len(),
        log_time_ordered: ordered,
    })
}
