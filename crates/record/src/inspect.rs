//! Reading recordings back: what a file holds, by rerun's own decoder and the mcap reader.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use crate::{Gap, RecordError};

/// What an .rrd holds: the recording's data (`rows`...) and its blueprint apart.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RrdSummary {
    /// Rows logged, by entity path.
    pub rows: BTreeMap<String, usize>,
    /// Static rows, by entity path.
    pub static_rows: BTreeMap<String, usize>,
    /// Timelines met, with the rows logged on each.
    pub timelines: BTreeMap<String, usize>,
    /// Footers (RRD manifests) read: one per store, so 2 for a complete file of saltus (the
    /// recording and its blueprint).
    pub footers: usize,
    /// The timelines each entity's rows are on.
    pub entity_timelines: BTreeMap<String, BTreeSet<String>>,
    /// The components logged at each entity, e.g. `Mesh3D:vertex_normals`.
    pub components: BTreeMap<String, BTreeSet<String>>,
    /// For each entity with a `Mesh3D`, the extent of its vertices in the plane:
    /// [x min, x max, y min, y max], m.
    pub mesh_extents: BTreeMap<String, [f64; 4]>,
    /// Entities of the blueprint (the viewer's layout), e.g. `/viewport`, `/view/<id>`.
    pub blueprint_entities: BTreeSet<String>,
    /// The view classes of the blueprint (`3D`, `TimeSeries`, `TextLog`...) with their
    /// origins, as (class, origin), sorted.
    pub blueprint_views: Vec<(String, String)>,
    /// Whether the file asks the viewer to make its blueprint the active and default one.
    pub blueprint_activated: bool,
    /// The eyes the blueprint sets (`EyeControls3D`), by property path
    /// (`/view/<id>/EyeControls3D`): (position, look target), m.
    pub blueprint_eyes: BTreeMap<String, ([f64; 3], [f64; 3])>,
    /// The scalars logged, by entity then timeline: (time, value) in the order logged (time
    /// as rerun stores it: ns for `sim_time`, the number for sequences).
    pub scalars: BTreeMap<String, BTreeMap<String, Vec<(i64, f64)>>>,
}

fn incomplete(path: &Path, gap: Gap) -> RecordError {
    RecordError::Incomplete { path: path.to_owned(), gap }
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
        .map_err(|e| incomplete(path, Gap::NotRrd(e)))?;
    let mut out = RrdSummary::default();
    for msg in messages.by_ref() {
        let msg = msg.map_err(|e| incomplete(path, Gap::Decode(e)))?;
        let (store, arrow) = match msg {
            LogMsg::ArrowMsg(store, arrow) => (store, arrow),
            LogMsg::BlueprintActivationCommand(cmd) => {
                out.blueprint_activated |= cmd.make_active && cmd.make_default;
                continue;
            }
            LogMsg::SetStoreInfo(_) => continue,
        };
        let chunk = Chunk::from_arrow_msg(&arrow).map_err(|e| incomplete(path, Gap::Chunk(e)))?;
        let entity = chunk.entity_path().to_string();
        if store.kind() == rerun::StoreKind::Blueprint {
            blueprint_chunk(&chunk, &mut out);
            blueprint_eye(&chunk, &mut out);
            out.blueprint_entities.insert(entity);
            continue;
        }
        let rows = chunk.num_rows();
        out.entity_timelines
            .entry(entity.clone())
            .or_default()
            .extend(chunk.timelines().keys().map(ToString::to_string));
        out.components
            .entry(entity.clone())
            .or_default()
            .extend(chunk.component_descriptors().map(|d| d.component.to_string()));
        let positions = rerun::Mesh3D::descriptor_vertex_positions().component;
        for row in chunk.iter_component::<rerun::components::Position3D>(positions) {
            let e = out.mesh_extents.entry(entity.clone()).or_insert([
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
            ]);
            for p in row.iter() {
                let (x, y) = (f64::from(p.x()), f64::from(p.y()));
                *e = [e[0].min(x), e[1].max(x), e[2].min(y), e[3].max(y)];
            }
        }
        let scalar = rerun::Scalars::descriptor_scalars().component;
        if !chunk.is_static() {
            for name in chunk.timelines().keys() {
                let values = chunk
                    .iter_component_indices(*name, scalar)
                    .zip(chunk.iter_component::<rerun::components::Scalar>(scalar))
                    .flat_map(|((t, _), row)| {
                        row.iter().map(|v| (t.as_i64(), v.0.0)).collect::<Vec<_>>()
                    });
                let e = out.scalars.entry(entity.clone()).or_default();
                e.entry(name.to_string()).or_default().extend(values);
            }
            out.scalars.retain(|_, by_timeline| by_timeline.values().any(|v| !v.is_empty()));
        }
        if chunk.is_static() {
            *out.static_rows.entry(entity.clone()).or_default() += rows;
        }
        *out.rows.entry(entity).or_default() += rows;
        for name in chunk.timelines().keys() {
            *out.timelines.entry(name.to_string()).or_default() += rows;
        }
    }
    out.footers = messages.rrd_manifests().map_err(|e| incomplete(path, Gap::Footer(e)))?.len();
    if out.rows.is_empty() {
        return Err(incomplete(path, Gap::NoData));
    }
    if out.footers == 0 {
        return Err(incomplete(path, Gap::NoFooter));
    }
    Ok(out)
}

/// The views of a blueprint chunk: (class, origin) of each `ViewBlueprint` row.
fn blueprint_chunk(chunk: &rerun::log::Chunk, out: &mut RrdSummary) {
    use rerun::blueprint::components::{ViewClass, ViewOrigin};
    use rerun::external::re_sdk_types::blueprint::archetypes::ViewBlueprint;
    let classes: Vec<String> = chunk
        .iter_component::<ViewClass>(ViewBlueprint::descriptor_class_identifier().component)
        .flat_map(|row| row.iter().map(|c| c.0.to_string()).collect::<Vec<_>>())
        .collect();
    let origins: Vec<String> = chunk
        .iter_component::<ViewOrigin>(ViewBlueprint::descriptor_space_origin().component)
        .flat_map(|row| row.iter().map(|c| c.0.to_string()).collect::<Vec<_>>())
        .collect();
    for (class, origin) in classes.into_iter().zip(origins) {
        out.blueprint_views.push((class, origin));
    }
    out.blueprint_views.sort();
}

/// The eye of a blueprint chunk at a view's `EyeControls3D` path, if it sets one.
fn blueprint_eye(chunk: &rerun::log::Chunk, out: &mut RrdSummary) {
    use rerun::components::Position3D;
    use rerun::external::re_sdk_types::blueprint::archetypes::EyeControls3D;
    let first = |component| {
        chunk
            .iter_component::<Position3D>(component)
            .flat_map(|row| {
                row.iter().map(|p| [p.x(), p.y(), p.z()].map(f64::from)).collect::<Vec<_>>()
            })
            .next()
    };
    let position = first(EyeControls3D::descriptor_position().component);
    let target = first(EyeControls3D::descriptor_look_target().component);
    if let Some(eye) = position.zip(target) {
        out.blueprint_eyes.insert(chunk.entity_path().to_string(), eye);
    }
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
    let bad = |e: mcap::McapError| incomplete(path, Gap::Mcap(e));
    let summary = mcap::Summary::read(&bytes)
        .map_err(bad)?
        .ok_or_else(|| incomplete(path, Gap::NoSummary))?;
    let stats = summary.stats.clone().ok_or_else(|| incomplete(path, Gap::NoStatistics))?;
    let mut channels = BTreeMap::new();
    for (id, ch) in &summary.channels {
        let schema = ch.schema.as_ref().ok_or_else(|| incomplete(path, Gap::NoSchema))?;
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
