//! Where a batch writes each env's results: one contiguous buffer per field
//! (observations, rewards, flags, every info field), filled row by row by the worker
//! that stepped the env, so the binding hands NumPy arrays over these buffers to
//! Python without collecting anything per step (EnvPool's design).

use super::info::{InfoFields, InfoLevel, Value};

/// One info field over the batch: a block of `width` f64 per env, an i64 per env,
/// or a label per env (Python gets labels as a list).
#[derive(Debug)]
pub enum Column<'a> {
    /// `Value::Float` (width 1) or `Value::Floats` (width its length), row-major.
    Floats(&'a mut [f64], usize),
    /// `Value::Int`.
    Int(&'a mut [i64]),
    /// `Value::Label`.
    Label(&'a mut [Option<&'static str>]),
}

/// The shape of one info field, from an info of the batch's envs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ColumnSpec {
    /// The info key.
    pub name: String,
    /// The kind and width.
    pub kind: ColumnKind,
}

/// See [`Column`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColumnKind {
    /// A block of this many f64.
    Floats(usize),
    /// One i64.
    Int,
    /// One label.
    Label,
}

/// The info fields of `info` at `level`, in the order it visits them.
pub fn column_specs<I: InfoFields>(info: &I, level: InfoLevel, has_base: bool) -> Vec<ColumnSpec> {
    let mut specs = Vec::new();
    info.fields_at(level, has_base, &mut |name, value| {
        let kind = match value {
            Value::Float(_) => ColumnKind::Floats(1),
            Value::Floats(a) => ColumnKind::Floats(a.len()),
            Value::Int(_) => ColumnKind::Int,
            Value::Label(_) => ColumnKind::Label,
        };
        specs.push(ColumnSpec {
            name: name.to_string(),
            kind,
        });
    });
    specs
}

/// Rows of the info columns (all envs, or one chunk of them).
#[derive(Debug, Default)]
pub struct InfoBuffers<'a> {
    /// One per info field of `level`, in the info's field order.
    pub columns: Vec<Column<'a>>,
    /// Which fields the columns hold.
    pub level: InfoLevel,
}

impl<'a> InfoBuffers<'a> {
    /// Writes `info` into row `row`; fields beyond the columns, or of another kind
    /// or width than the column, are skipped (the layout is fixed by the batch's config).
    pub fn write<I: InfoFields>(&mut self, row: usize, info: &I, has_base: bool) {
        let mut k = 0;
        let columns = &mut self.columns;
        info.fields_at(self.level, has_base, &mut |_, value| {
            if let Some(column) = columns.get_mut(k) {
                match (column, value) {
                    (Column::Floats(data, 1), Value::Float(x)) => {
                        if let Some(slot) = data.get_mut(row) {
                            *slot = x;
                        }
                    }
                    (Column::Floats(data, w), Value::Floats(a)) if a.len() == *w => {
                        if let Some(slot) = data.get_mut(row * *w..(row + 1) * *w) {
                            slot.copy_from_slice(a);
                        }
                    }
                    (Column::Int(data), Value::Int(i)) => {
                        if let Some(slot) = data.get_mut(row) {
                            *slot = i64::try_from(i).unwrap_or(i64::MAX);
                        }
                    }
                    (Column::Label(data), Value::Label(l)) => {
                        if let Some(slot) = data.get_mut(row) {
                            *slot = l;
                        }
                    }
                    _ => {}
                }
            }
            k += 1;
        });
    }

    /// The same buffers, borrowed again (for repeated calls).
    pub fn reborrow(&mut self) -> InfoBuffers<'_> {
        let columns = self
            .columns
            .iter_mut()
            .map(|c| match c {
                Column::Floats(data, w) => Column::Floats(data, *w),
                Column::Int(data) => Column::Int(data),
                Column::Label(data) => Column::Label(data),
            })
            .collect();
        InfoBuffers {
            columns,
            level: self.level,
        }
    }

    /// The columns split into pieces of `rows` envs each.
    fn split(self, rows: usize) -> Vec<InfoBuffers<'a>> {
        let (width, level) = (self.columns.len(), self.level);
        let mut pieces: Vec<InfoBuffers<'a>> = Vec::new();
        for column in self.columns {
            let parts: Vec<Column<'a>> = match column {
                Column::Floats(data, w) => data.chunks_mut(rows * w.max(1)).map(|c| Column::Floats(c, w)).collect(),
                Column::Int(data) => data.chunks_mut(rows).map(Column::Int).collect(),
                Column::Label(data) => data.chunks_mut(rows).map(Column::Label).collect(),
            };
            for (j, part) in parts.into_iter().enumerate() {
                if pieces.len() <= j {
                    pieces.resize_with(j + 1, || InfoBuffers {
                        columns: Vec::with_capacity(width),
                        level,
                    });
                }
                pieces[j].columns.push(part);
            }
        }
        pieces
    }
}

/// Everything a batch reset or step writes, `num_envs` rows each.
#[derive(Debug, Default)]
pub struct Outputs<'a> {
    /// Observations, `num_envs x observation_dim`, as float32.
    pub obs: &'a mut [f32],
    /// Rewards (0 after a reset).
    pub reward: &'a mut [f64],
    /// Terminated flags.
    pub terminated: &'a mut [bool],
    /// Truncated flags.
    pub truncated: &'a mut [bool],
    /// Next-step and disabled autoreset: the env was reset this call; same-step: it
    /// ended this call (`final_obs` and `final_info` are its final data).
    pub flag: &'a mut [bool],
    /// The info of the latest reset or step.
    pub info: InfoBuffers<'a>,
    /// Same-step only (else empty): the final observations.
    pub final_obs: &'a mut [f32],
    /// Same-step only (else no columns): the final infos (zeros where no episode ended).
    pub final_info: InfoBuffers<'a>,
}

impl<'a> Outputs<'a> {
    /// The same buffers, borrowed again (for repeated calls).
    pub fn reborrow(&mut self) -> Outputs<'_> {
        Outputs {
            obs: &mut *self.obs,
            reward: &mut *self.reward,
            terminated: &mut *self.terminated,
            truncated: &mut *self.truncated,
            flag: &mut *self.flag,
            info: self.info.reborrow(),
            final_obs: &mut *self.final_obs,
            final_info: self.final_info.reborrow(),
        }
    }

    /// `count` pieces of `rows` envs each (the last may be shorter; all empty when
    /// the buffers are), for parallel workers; `obs_dim` is the observation length.
    pub(crate) fn split(self, rows: usize, obs_dim: usize, count: usize) -> Vec<Outputs<'a>> {
        let rows = rows.max(1);
        let d = obs_dim.max(1);
        let mut obs = self.obs.chunks_mut(rows * d);
        let mut reward = self.reward.chunks_mut(rows);
        let mut terminated = self.terminated.chunks_mut(rows);
        let mut truncated = self.truncated.chunks_mut(rows);
        let mut flag = self.flag.chunks_mut(rows);
        let mut final_obs = self.final_obs.chunks_mut(rows * d);
        let mut info = self.info.split(rows).into_iter();
        let mut final_info = self.final_info.split(rows).into_iter();
        let mut out = Vec::with_capacity(count);
        for _ in 0..count {
            let piece = Outputs {
                obs: obs.next().unwrap_or_default(),
                reward: reward.next().unwrap_or_default(),
                terminated: terminated.next().unwrap_or_default(),
                truncated: truncated.next().unwrap_or_default(),
                flag: flag.next().unwrap_or_default(),
                info: info.next().unwrap_or_default(),
                final_obs: final_obs.next().unwrap_or_default(),
                final_info: final_info.next().unwrap_or_default(),
            };
            out.push(piece);
        }
        out
    }
}

/// `src` as float32 into `dst` (the lengths must match; extra entries are left alone).
pub(crate) fn write_f32(dst: &mut [f32], src: &[f64]) {
    for (d, s) in dst.iter_mut().zip(src) {
        *d = *s as f32;
    }
}
