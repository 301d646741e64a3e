//! N environments of one configuration stepped in parallel on a dedicated worker pool (the vector
//! env's core, docs/architecture.md).
//!
//! The batch owns its envs and, for `threads > 1`, a [`WorkerPool`] of `threads - 1` workers that poll
//! for the next call for a while instead of sleeping at once: a step splits the envs into `threads` contiguous chunks,
//! and the calling thread and the workers each claim one (a worker that wakes late leaves its chunk to
//! whichever thread is free first). Where the host keeps the workers from running, a gate
//! (`parallel_gate`) has the calling thread step the chunks alone for a while.
//! `step` validates the whole batch first
//! (shapes, non-finite actions, envs that need a reset), so on error nothing has been stepped, then steps
//! every env in parallel writing into caller-owned, row-major buffers. Env `i` is seeded with `seed + i`
//! and depends on nothing else, so its trajectory is the same for every batch size and thread count.
//! Autoreset is left to the caller ([`BatchEnv::reset_one`]); each env keeps the [`StepInfo`] of its
//! last reset or step ([`Env::info`]) for info dicts.

use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use super::parallel_gate::ParallelGate;
use super::worker_pool::WorkerPool;
use super::{Env, EnvConfig, ResetOptions, StepInfo, ACTION_SIZE};
use crate::error::{Error, Result};

/// N environments of one configuration, stepped in parallel.
#[derive(Debug)]
pub struct BatchEnv {
    envs: Vec<Env>,
    /// `threads - 1` workers beside the calling thread; `None` for one thread.
    pool: Option<WorkerPool>,
    /// Whether the next call uses the pool: not while the host keeps its workers from running.
    gate: ParallelGate,
    threads: usize,
    obs_size: usize,
}

impl BatchEnv {
    /// Builds `n` environments of `config` stepped by `threads` threads (the caller and a pool of
    /// `threads - 1` workers).
    ///
    /// # Errors
    /// [`Error::InvalidOption`] for `n == 0`, `threads == 0`, a pool that cannot be built, or an invalid
    /// `config` (as [`Env::new`]).
    pub fn new(config: EnvConfig, n: usize, threads: usize) -> Result<Self> {
        if n == 0 {
            return Err(Error::InvalidOption {
                name: "num_envs".into(),
                value: "0".into(),
                allowed: "an integer >= 1".into(),
            });
        }
        if threads == 0 {
            return Err(Error::InvalidOption {
                name: "threads".into(),
                value: "0".into(),
                allowed: "an integer >= 1".into(),
            });
        }
        let first = Env::new(config)?;
        let obs_size = first.layout().size;
        let mut envs = Vec::with_capacity(n);
        envs.resize(n, first);
        let pool = if threads == 1 {
            None
        } else {
            let pool =
                WorkerPool::new(threads - 1, "srl-batch").map_err(|e| Error::InvalidOption {
                    name: "threads".into(),
                    value: format!("{threads} ({e})"),
                    allowed: "a thread count the system can start".into(),
                })?;
            Some(pool)
        };
        Ok(Self {
            envs,
            pool,
            gate: ParallelGate::default(),
            threads,
            obs_size,
        })
    }

    /// Number of environments.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Whether the batch is empty (never: `new` requires `n >= 1`).
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// Threads that step the batch (the calling thread included).
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Length of one observation row.
    pub fn obs_size(&self) -> usize {
        self.obs_size
    }

    /// The environments.
    pub fn envs(&self) -> &[Env] {
        &self.envs
    }

    /// Environment `i` (panics if out of range, like slice indexing).
    pub fn env(&self, i: usize) -> &Env {
        &self.envs[i]
    }

    /// Environment `i`, mutably (e.g. for `set_state`).
    ///
    /// # Errors
    /// [`Error::InvalidOption`] if `i` is out of range.
    pub fn env_mut(&mut self, i: usize) -> Result<&mut Env> {
        self.check_index(i)?;
        Ok(&mut self.envs[i])
    }

    /// The info of every env's last reset or step ([`Env::info`]; `None` before its first reset).
    pub fn infos(&self) -> impl ExactSizeIterator<Item = Option<&StepInfo>> {
        self.envs.iter().map(Env::info)
    }

    /// The info of env `i`'s last reset or step (`None` before its first reset or out of range).
    pub fn info(&self, i: usize) -> Option<&StepInfo> {
        self.envs.get(i).and_then(Env::info)
    }

    /// Whether env `i` needs a reset before it can step.
    pub fn is_done(&self, i: usize) -> bool {
        self.envs.get(i).is_none_or(Env::is_done)
    }

    fn check_index(&self, i: usize) -> Result<()> {
        if i >= self.envs.len() {
            return Err(Error::InvalidOption {
                name: "index".into(),
                value: i.to_string(),
                allowed: format!("0..{}", self.envs.len()),
            });
        }
        Ok(())
    }

    /// Resets every env, env `i` with seed `seed + i` (wrapping), in parallel.
    ///
    /// # Errors
    /// The first (lowest-index) reset error.
    pub fn reset_all(&mut self, seed: u64) -> Result<()> {
        self.reset_all_with(seed, ResetOptions::default())
    }

    /// [`BatchEnv::reset_all`] with reset options (the same for every env).
    ///
    /// # Errors
    /// The first (lowest-index) reset error.
    pub fn reset_all_with(&mut self, seed: u64, options: ResetOptions) -> Result<()> {
        let mut items: Vec<(usize, &mut Env)> = self.envs.iter_mut().enumerate().collect();
        run_items(
            self.pool.as_mut().map(|p| (p, &mut self.gate)),
            &mut items,
            |(i, env)| env.reset(seed.wrapping_add(*i as u64), options).map(|_| ()),
        )
    }

    /// Resets env `i` with `seed` (the caller's autoreset).
    ///
    /// # Errors
    /// [`Error::InvalidOption`] for an index out of range; any [`Env::reset`] error.
    pub fn reset_one(&mut self, i: usize, seed: u64) -> Result<&[f32]> {
        self.reset_one_with(i, seed, ResetOptions::default())
    }

    /// [`BatchEnv::reset_one`] with reset options.
    ///
    /// # Errors
    /// As [`BatchEnv::reset_one`].
    pub fn reset_one_with(&mut self, i: usize, seed: u64, options: ResetOptions) -> Result<&[f32]> {
        self.check_index(i)?;
        self.envs[i].reset(seed, options)
    }

    /// Copies every env's current observation into `out` (N × obs_size, row-major).
    ///
    /// # Errors
    /// [`Error::WrongLength`] if `out` has the wrong length.
    pub fn write_observations(&self, out: &mut [f32]) -> Result<()> {
        let expected = self.envs.len() * self.obs_size;
        if out.len() != expected {
            return Err(Error::WrongLength {
                name: "obs_out",
                got: out.len(),
                expected,
            });
        }
        for (env, row) in self.envs.iter().zip(out.chunks_exact_mut(self.obs_size)) {
            row.copy_from_slice(env.observation());
        }
        Ok(())
    }

    /// Like [`BatchEnv::step`], but only the envs with `active[i]` are validated and stepped; the rows
    /// of the others are left untouched in every output buffer (the vector env's `NEXT_STEP` autoreset
    /// resets those envs instead of stepping them). The whole batch is validated first: on error
    /// nothing has been stepped.
    ///
    /// # Errors
    /// As [`BatchEnv::step`], plus [`Error::WrongLength`] for `active`; only active envs are checked
    /// for non-finite actions and for having ended.
    pub fn step_masked(
        &mut self,
        actions: &[f32],
        active: &[bool],
        obs_out: &mut [f32],
        reward_out: &mut [f64],
        terminated_out: &mut [bool],
        truncated_out: &mut [bool],
    ) -> Result<()> {
        self.step_rows(
            actions,
            Some(active),
            obs_out,
            reward_out,
            terminated_out,
            truncated_out,
        )
    }

    /// Steps every env with its row of `actions` (N × 16, row-major) in parallel, writing observations
    /// (N × obs_size), rewards, terminated and truncated flags. The whole batch is validated first:
    /// on error nothing has been stepped.
    ///
    /// # Errors
    /// [`Error::WrongLength`] for a buffer of the wrong length; [`Error::NonFinite`] named
    /// `"actions row"` with the index of the first env whose action has a NaN or infinity;
    /// [`Error::InvalidCall`] naming the first env that was never reset or whose episode ended.
    pub fn step(
        &mut self,
        actions: &[f32],
        obs_out: &mut [f32],
        reward_out: &mut [f64],
        terminated_out: &mut [bool],
        truncated_out: &mut [bool],
    ) -> Result<()> {
        self.step_rows(
            actions,
            None,
            obs_out,
            reward_out,
            terminated_out,
            truncated_out,
        )
    }

    /// [`BatchEnv::step`] (`active` = `None`: every env) and [`BatchEnv::step_masked`]: validates the
    /// whole batch, then steps the active envs in parallel.
    fn step_rows(
        &mut self,
        actions: &[f32],
        active: Option<&[bool]>,
        obs_out: &mut [f32],
        reward_out: &mut [f64],
        terminated_out: &mut [bool],
        truncated_out: &mut [bool],
    ) -> Result<()> {
        let n = self.envs.len();
        let lengths: [(&'static str, usize, usize); 6] = [
            ("actions", actions.len(), n * ACTION_SIZE),
            ("active", active.map_or(n, <[bool]>::len), n),
            ("obs_out", obs_out.len(), n * self.obs_size),
            ("reward_out", reward_out.len(), n),
            ("terminated_out", terminated_out.len(), n),
            ("truncated_out", truncated_out.len(), n),
        ];
        for (name, got, expected) in lengths {
            if got != expected {
                return Err(Error::WrongLength {
                    name,
                    got,
                    expected,
                });
            }
        }
        let on = |i: usize| active.is_none_or(|a| a[i]);
        let bad_row = actions
            .chunks_exact(ACTION_SIZE)
            .enumerate()
            .position(|(i, row)| on(i) && row.iter().any(|a| !a.is_finite()));
        if let Some(index) = bad_row {
            return Err(Error::NonFinite {
                name: "actions row",
                index,
            });
        }
        if let Some(i) = (0..n).find(|&i| on(i) && self.envs[i].is_done()) {
            let why = if self.envs[i].state().is_none() {
                "was never reset"
            } else {
                "has ended its episode"
            };
            return Err(Error::InvalidCall(format!(
                "env {i} {why}; call reset_one({i}, seed) before step()"
            )));
        }
        let mut items: Vec<StepItem<'_>> = self
            .envs
            .iter_mut()
            .zip(actions.chunks_exact(ACTION_SIZE))
            .zip(obs_out.chunks_exact_mut(self.obs_size))
            .zip(reward_out.iter_mut())
            .zip(terminated_out.iter_mut())
            .zip(truncated_out.iter_mut())
            .enumerate()
            .filter(|(i, _)| on(*i))
            .map(
                |(_, (((((env, action), obs), reward), terminated), truncated))| StepItem {
                    env,
                    action,
                    obs,
                    reward,
                    terminated,
                    truncated,
                },
            )
            .collect();
        run_items(
            self.pool.as_mut().map(|p| (p, &mut self.gate)),
            &mut items,
            |item| {
                let r = item.env.step(item.action)?;
                item.obs.copy_from_slice(item.env.observation());
                *item.reward = r.reward;
                *item.terminated = r.terminated;
                *item.truncated = r.truncated;
                Ok(())
            },
        )
    }
}

/// One env's share of a batch step: the env, its action row and its output slots.
struct StepItem<'a> {
    env: &'a mut Env,
    action: &'a [f32],
    obs: &'a mut [f32],
    reward: &'a mut f64,
    terminated: &'a mut bool,
    truncated: &'a mut bool,
}

/// Runs `work` on every item, in contiguous chunks, one per thread of `pool` (none: all on the calling
/// thread). A thread takes the next unclaimed chunk until none is left, so a worker that wakes late
/// leaves its chunk to one that is free. Each chunk runs to its first error; the lowest-index error is
/// returned (the same for every thread count). While the gate says the pool's calls are slower than
/// the calling thread alone ([`ParallelGate`]), the calling thread runs the same chunks by itself.
fn run_items<T: Send>(
    pool: Option<(&mut WorkerPool, &mut ParallelGate)>,
    items: &mut [T],
    work: impl Fn(&mut T) -> Result<()> + Sync,
) -> Result<()> {
    let Some((pool, gate)) = pool.filter(|_| items.len() > 1) else {
        return items.iter_mut().try_for_each(work);
    };
    let total = items.len();
    // Contiguous chunks, not envs claimed one at a time: measured 1.90 against 1.75 times one thread
    // at N = 8 (criterion `batch/step`), each thread's envs staying in its own cache.
    let size = total.div_ceil(pool.threads());
    // One lock per chunk, taken once by the thread that claims it: uncontended, no unsafe aliasing.
    let chunks: Vec<Mutex<(&mut [T], Result<()>)>> = items
        .chunks_mut(size)
        .map(|chunk| Mutex::new((chunk, Ok(()))))
        .collect();
    let run_chunk = |chunk: &Mutex<(&mut [T], Result<()>)>| {
        let mut chunk = chunk.lock().unwrap_or_else(|e| e.into_inner());
        let (items, result) = &mut *chunk;
        *result = items.iter_mut().try_for_each(&work);
        items.len()
    };
    if gate.parallel() {
        // The calling thread times its own chunks: its time per item, times the items, is what it
        // would have taken alone.
        let caller = std::thread::current().id();
        let (caller_nanos, caller_items) = (AtomicU64::new(0), AtomicUsize::new(0));
        let next = AtomicUsize::new(0);
        let start = Instant::now();
        pool.run(&|| {
            let on_caller = std::thread::current().id() == caller;
            while let Some(chunk) = chunks.get(next.fetch_add(1, Ordering::Relaxed)) {
                let t0 = on_caller.then(Instant::now);
                let n = run_chunk(chunk);
                if let Some(t0) = t0 {
                    caller_nanos.fetch_add(t0.elapsed().as_nanos() as u64, Ordering::Relaxed);
                    caller_items.fetch_add(n, Ordering::Relaxed);
                }
            }
        });
        let wall = start.elapsed().as_secs_f64();
        let n = caller_items.into_inner();
        let per_item = caller_nanos.into_inner() as f64 * 1e-9 / n.max(1) as f64;
        gate.record(wall, (n > 0).then_some(per_item * total as f64));
    } else {
        chunks.iter().for_each(|chunk| {
            run_chunk(chunk);
        });
    }
    chunks
        .into_iter()
        .try_for_each(|chunk| chunk.into_inner().unwrap_or_else(|e| e.into_inner()).1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::TaskVariant;

    /// Steps `batch` `steps` times with fixed varied actions, resetting ended envs; the observations.
    fn run(batch: &mut BatchEnv, steps: usize) -> Vec<f32> {
        let n = batch.len();
        let size = batch.obs_size();
        let (mut obs, mut reward) = (vec![0.0; n * size], vec![0.0; n]);
        let (mut terminated, mut truncated) = (vec![false; n], vec![false; n]);
        let actions: Vec<f32> = (0..n * ACTION_SIZE)
            .map(|k| (k % 7) as f32 * 0.05 - 0.15)
            .collect();
        batch.reset_all(11).unwrap();
        let mut out = Vec::new();
        for _ in 0..steps {
            batch
                .step(
                    &actions,
                    &mut obs,
                    &mut reward,
                    &mut terminated,
                    &mut truncated,
                )
                .unwrap();
            for i in 0..n {
                if terminated[i] || truncated[i] {
                    batch.reset_one(i, 100 + i as u64).unwrap();
                }
            }
            out.extend_from_slice(&obs);
        }
        out
    }

    /// In a serial spell the calling thread steps the pool's chunks alone: the same episodes.
    #[test]
    fn a_serial_spell_steps_like_the_pool_and_like_one_thread() {
        let config =
            EnvConfig::from_overrides(TaskVariant::Trace, r#"{"max_episode_steps": 17}"#).unwrap();
        let mut one = BatchEnv::new(config.clone(), 5, 1).unwrap();
        let mut pooled = BatchEnv::new(config.clone(), 5, 3).unwrap();
        let mut spell = BatchEnv::new(config, 5, 3).unwrap();
        spell.gate.force_spell(u32::MAX);
        let reference = run(&mut one, 40);
        assert_eq!(run(&mut pooled, 40), reference);
        assert_eq!(run(&mut spell, 40), reference);
        assert!(!spell.gate.parallel(), "still in its spell");
    }
}
