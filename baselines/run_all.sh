#!/usr/bin/env bash
# Reproduces baselines/results/ (the runs of baselines/README.md), two training processes at a time.
#   bash baselines/run_all.sh            # every phase, in order (≈ 97 min of training on 2 cores)
#   bash baselines/run_all.sh reach      # one phase: reach | trace | seeds | assembly | eval_ref | eval_models |
#                                        #   dagger_joint | dagger_ee | dagger_mild | bc_ppo | bc_ppo_ee | ppo_secure |
#                                        #   ppo_reach_ee | dagger_secure_obs | dagger_secure_teacher |
#                                        #   dagger_reach_teacher | dagger_assembly | eval_imitation | report
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
RUNS=baselines/runs
RES=baselines/results
mkdir -p "$RUNS/logs" "$RES"

train() {  # algo env-short env-id seed minutes [variant]   (variant: configs/<algo>_<env>_<variant>.json)
  local name=$1 cfg=baselines/configs/$1_$2.json
  if [ -n "${6:-}" ]; then name=$1-$6; cfg=baselines/configs/$1_$2_$6.json; fi
  $PY baselines/train.py --algo "$1" --env "$3" --seed "$4" --timesteps 50000000 --wall-minutes "$5" \
    --config "$cfg" --out "$RUNS/${name}_$2_s$4" > "$RUNS/logs/${name}_$2_s$4.log" 2>&1
  $PY baselines/evaluate.py --policy "$RUNS/${name}_$2_s$4/final_model.zip" --env "$3" --episodes 20 \
    --json "$RES/eval_${name}_$2_s$4.json" > "$RUNS/logs/eval_${name}_$2_s$4.txt"
}

imitate() {  # config-name label env-id seed minutes   (configs/<config-name>.json; run <label>_<env>_s<seed>)
  local env=$(echo "$3" | sed -E 's#.*/([A-Za-z]+)-v0#\1#' | tr A-Z a-z)
  local run=$2_${env}_s$4
  $PY baselines/imitate.py --config "baselines/configs/$1.json" --seed "$4" --wall-minutes "$5" \
    --out "$RUNS/$run" > "$RUNS/logs/$run.log" 2>&1
  publish "$2" "$3" "$4"
}

publish() {  # label env-id seed: commit the run's best (DAgger) and round-0 (BC) models, evaluate both
  local env=$(echo "$2" | sed -E 's#.*/([A-Za-z]+)-v0#\1#' | tr A-Z a-z)
  local run=$1_${env}_s$3
  mkdir -p baselines/models
  cp "$RUNS/$run/best_model.zip" "baselines/models/$run.zip"  # best on validation seeds 5000.., not eval
  cp "$RUNS/$run/train.json" "$RES/train_$run.json"
  cp "$RUNS/$run/progress.csv" "$RES/progress_$run.csv"   # its learning curve (plot.py)
  evaluate_model "$run" "$2" "$(label_of "$1")" "$3"
  # round 0 (pure expert data) is behaviour cloning: the BC row, with its own wall time and samples
  local bc=bc${1#dagger}_${env}_s$3
  cp "$RUNS/$run/bc_model.zip" "baselines/models/$bc.zip"
  $PY -c "import json,sys; t=json.load(open(sys.argv[1])); json.dump({**t, **t['bc'], 'algo': 'bc'}, open(sys.argv[2], 'w'), indent=2)" \
    "$RUNS/$run/train.json" "$RES/train_$bc.json"
  evaluate_model "$bc" "$2" "$(label_of "${bc%%_*}")" "$3"   # bc, or bc-obs for dagger-obs-…
}

label_of() {  # run-name prefix -> table label: the control mode (-joint / -ee) is a column of its own
  local l=${1%-joint}; echo "${l%-ee}"
}

evaluate_model() {  # run env-id label train-seed: the committed zip on 100 evaluation seeds 10000..10099
  $PY baselines/evaluate.py --policy "baselines/models/$1.zip" --env "$2" --episodes 100 --seed 10000 \
    --label "$3" --train-seed "$4" --json "$RES/eval_$1.json" > "$RUNS/logs/eval_$1.txt"
}

rl_publish() {  # algo env-short env-id minutes variant mode: train seed 0, commit the zip, 100 eval seeds
  local run=$1-$5_$2_s0 model=$1-$6_$2_s0
  train "$1" "$2" "$3" 0 "$4" "$5"
  rm "$RES/eval_$run.json"  # train's 20-episode check; the committed zip gets 100 below
  # without the Adam moments (a fresh optimizer), so the committed zip stays < 1 MB
  $PY -c "import sys; from stable_baselines3 import PPO; m = PPO.load(sys.argv[1], device='cpu'); \
m.policy.optimizer = m.policy.optimizer_class(m.policy.parameters(), lr=1e-4); m.save(sys.argv[2])" \
    "$RUNS/$run/final_model.zip" "baselines/models/$model.zip"
  cp "$RUNS/$run/train.json" "$RES/train_$model.json"
  cp "$RUNS/$run/progress.csv" "$RES/progress_$model.csv"
  evaluate_model "$model" "$3" "$1" 0
}

phase() {
  case "$1" in
    reach)    train ppo reach srl_gym/Reach-v0 0 7 & train ppo reach srl_gym/Reach-v0 1 7 & wait ;;
    trace)    train ppo trace srl_gym/Trace-v0 0 30 shaped & train sac trace srl_gym/Trace-v0 0 30 shaped & wait ;;
    seeds)    train ppo trace srl_gym/Trace-v0 1 30 shaped & train ppo trace srl_gym/Trace-v0 2 30 shaped & wait ;;
    assembly) train ppo assembly srl_gym/Assembly-v0 0 30 shaped &
              { train ppo reach srl_gym/Reach-v0 2 7; train sac reach srl_gym/Reach-v0 0 14; } & wait ;;
    eval_ref)
      for env in Reach Trace Secure Assembly; do
        low=$(echo "$env" | tr A-Z a-z)
        for p in expert random zero; do
          [ "$p" = zero ] && [ "$env" = Assembly ] && continue
          $PY baselines/evaluate.py --policy $p --env "srl_gym/$env-v0" --episodes 20 --json "$RES/eval_${p}_${low}.json"
        done
      done ;;
    eval_models)  # re-evaluate every trained model on the current build (after an env change)
      for m in "$RUNS"/*/final_model.zip; do
        run=$(basename "$(dirname "$m")")          # e.g. ppo-shaped_trace_s0
        env=$(echo "$run" | sed -E 's/^[^_]+_([a-z]+)_s[0-9]+$/\1/')
        id="srl_gym/$(echo "${env:0:1}" | tr a-z A-Z)${env:1}-v0"
        $PY baselines/evaluate.py --policy "$m" --env "$id" --episodes 20 --json "$RES/eval_$run.json" \
          > "$RUNS/logs/eval_$run.txt"
      done ;;
    dagger_joint)  # DAgger (and BC = its round 0) in joint_delta with the relative features, one at a time
      imitate dagger_secure_joint dagger-joint srl_gym/Secure-v0 0 10
      imitate dagger_trace_joint dagger-joint srl_gym/Trace-v0 0 10
      imitate dagger_reach_joint dagger-joint srl_gym/Reach-v0 0 6 ;;
    dagger_ee)     # the same in ee_delta (task space), one at a time
      imitate dagger_reach_ee dagger-ee srl_gym/Reach-v0 0 4
      imitate dagger_trace_ee_catchup dagger-ee srl_gym/Trace-v0 0 30   # memoryless + catch-up labels (15 min)
      imitate dagger_trace_ee_catchup dagger-ee srl_gym/Trace-v0 1 30   # its second training seed
      imitate dagger_secure_ee dagger-ee srl_gym/Secure-v0 0 8
      imitate dagger_assembly_ee dagger-ee srl_gym/Assembly-v0 0 8 ;;
    bc_ppo)  # PPO fine-tuning from the Reach-v0 DAgger model (joint_delta): small log std, value warm-up, lr 1e-4
      train ppo reach srl_gym/Reach-v0 0 5 bcinit
      rm "$RES/eval_ppo-bcinit_reach_s0.json"  # train's 20-episode check; the committed zip gets 100 below
      # without the Adam moments (a fresh optimizer), so the committed zip stays < 1 MB
      $PY -c "import sys; from stable_baselines3 import PPO; m = PPO.load(sys.argv[1], device='cpu'); \
m.policy.optimizer = m.policy.optimizer_class(m.policy.parameters(), lr=1e-4); m.save(sys.argv[2])" \
        "$RUNS/ppo-bcinit_reach_s0/final_model.zip" baselines/models/bc-ppo-joint_reach_s0.zip
      cp "$RUNS/ppo-bcinit_reach_s0/train.json" "$RES/train_bc-ppo-joint_reach_s0.json"
      evaluate_model bc-ppo-joint_reach_s0 srl_gym/Reach-v0 bc-ppo 0 ;;
    dagger_mild)  # the Trace-v0 DAgger-ee recipe in the perturbed env (perturbation "mild"), 15 min
      imitate dagger_trace_ee_mild dagger-mild-ee srl_gym/Trace-v0 0 30
      $PY -m srl_gym.cli evaluate --policy baselines/models/dagger-mild-ee_trace_s0.zip --env srl_gym/Trace-v0 \
        --episodes 100 --seed 10000 --perturbation mild --json results/robustness/eval_dagger-mild-ee_trace_mild.json
      $PY -m srl_gym.cli evaluate --policy baselines/models/dagger-ee_trace_s0.zip --env srl_gym/Trace-v0 \
        --episodes 100 --seed 10000 --perturbation mild --json results/robustness/eval_dagger-ee_trace_mild.json ;;
    bc_ppo_ee)  # the same fine-tuning in ee_delta, from the Reach-v0 DAgger-ee model (10 min)
      train ppo reach srl_gym/Reach-v0 0 10 ee-bcinit
      rm "$RES/eval_ppo-ee-bcinit_reach_s0.json"  # train's 20-episode check; the committed zip gets 100 below
      $PY -c "import sys; from stable_baselines3 import PPO; m = PPO.load(sys.argv[1], device='cpu'); \
m.policy.optimizer = m.policy.optimizer_class(m.policy.parameters(), lr=1e-4); m.save(sys.argv[2])" \
        "$RUNS/ppo-ee-bcinit_reach_s0/final_model.zip" baselines/models/bc-ppo-ee_reach_s0.zip
      cp "$RUNS/ppo-ee-bcinit_reach_s0/train.json" "$RES/train_bc-ppo-ee_reach_s0.json"
      cp "$RUNS/ppo-ee-bcinit_reach_s0/progress.csv" "$RES/progress_bc-ppo-ee_reach_s0.csv"
      evaluate_model bc-ppo-ee_reach_s0 srl_gym/Reach-v0 bc-ppo 0 ;;
    ppo_secure)  # PPO on Secure-v0 (joint_delta): the main arm's channels fixed (hold still, gripper closed),
                 # a via point beside the worker in the shaping (configs/ppo_secure_via.json), 30 min
      rl_publish ppo secure srl_gym/Secure-v0 30 via joint ;;
    dagger_secure_obs)  # DAgger on Secure-v0 (joint_delta) with observation-function approach labels
                        # (expert approach_from_observation, memoryless stages 7-8), main arm held still
      imitate dagger_secure_obs_joint dagger-obs-joint srl_gym/Secure-v0 0 20 ;;
    dagger_secure_teacher)  # DAgger on Secure-v0 (ee_delta) labelled by the scripted task-space teacher
                            # (srl_gym.teachers), the network seeing only the secondary arm, its goal, the
                            # grasps and the tube (configs/dagger_secure_teacher_ee.json), 25 min; and the
                            # teacher itself on the evaluation seeds
      $PY baselines/evaluate.py --policy teacher:secure_grasp --control-mode ee_delta --env srl_gym/Secure-v0 \
        --episodes 100 --seed 10000 --label teacher --json "$RES/eval_teacher_secure.json" \
        > "$RUNS/logs/eval_teacher_secure.txt"
      imitate dagger_secure_teacher_ee dagger-teacher-ee srl_gym/Secure-v0 0 25 ;;
    dagger_reach_teacher)  # the same on Reach-v0 with the main arm's teacher (configs/dagger_reach_teacher_ee.json)
      $PY baselines/evaluate.py --policy teacher:reach_grasp --control-mode ee_delta --env srl_gym/Reach-v0 \
        --episodes 100 --seed 10000 --label teacher --json "$RES/eval_teacher_reach.json" \
        > "$RUNS/logs/eval_teacher_reach.txt"
      imitate dagger_reach_teacher_ee dagger-teacher-ee srl_gym/Reach-v0 0 25 ;;
    dagger_assembly)  # after dagger_ee, dagger_secure_teacher and dagger_reach_teacher: Assembly-v0 as a
                      # chain of learners (models/chain-ee_assembly_s0.json), each trained in the states the
                      # skills around it leave (imitate.py's context): the Trace-v0 DAgger-ee learner on
                      # stages 3-6 between a held stage 1, the Reach learner in 2 and the Secure teacher in
                      # 7-8 (configs/dagger_assembly_trace_ee.json, 30 min), then the Secure learner on 7-8
                      # after those learners (configs/dagger_assembly_secure_ee.json, 25 min); the chain
                      # holds still in stages 1 and 8 as the expert does (its Secure learner acts in 7); 100 seeds
      mkdir -p baselines/models/chain  # the chain's parts, not evaluated alone (eval_imitation)
      for part in trace secure; do
        run=dagger-$part-ee_assembly_s0
        $PY baselines/imitate.py --config "baselines/configs/dagger_assembly_${part}_ee.json" --seed 0 \
          --wall-minutes $([ $part = trace ] && echo 30 || echo 25) --out "$RUNS/$run" > "$RUNS/logs/$run.log" 2>&1
        cp "$RUNS/$run/best_model.zip" "baselines/models/chain/$run.zip"
        cp "$RUNS/$run/train.json" "$RES/train_$run.json"
        cp "$RUNS/$run/progress.csv" "$RES/progress_$run.csv"
      done
      # the chain's training: its learners' runs together (wall time and samples add up)
      $PY -c "import json,sys; ts=[json.load(open(p)) for p in sys.argv[2:]]; \
json.dump({'algo': 'chain', 'parts': sys.argv[2:], 'wall_s': sum(t['wall_s'] for t in ts), \
'samples': sum(t['samples'] for t in ts)}, open(sys.argv[1], 'w'), indent=2)" "$RES/train_chain-ee_assembly_s0.json" \
        "$RES/train_dagger-teacher-ee_reach_s0.json" "$RES/train_dagger-ee_trace_s0.json" \
        "$RES/train_dagger-trace-ee_assembly_s0.json" "$RES/train_dagger-teacher-ee_secure_s0.json" \
        "$RES/train_dagger-secure-ee_assembly_s0.json"
      $PY baselines/evaluate.py --policy baselines/models/chain-ee_assembly_s0.json --env srl_gym/Assembly-v0 \
        --episodes 100 --seed 10000 --label chain --train-seed 0 --json "$RES/eval_chain-ee_assembly_s0.json" \
        > "$RUNS/logs/eval_chain-ee_assembly_s0.txt" ;;
    ppo_reach_ee)  # plain PPO on Reach-v0 in ee_delta (configs/ppo_reach_ee.json), 10 min
      rl_publish ppo reach srl_gym/Reach-v0 10 ee ee ;;
    eval_imitation)  # re-evaluate every committed imitation model (after an env change)
      for m in baselines/models/*.zip; do
        run=$(basename "$m" .zip)                   # e.g. dagger-ee_trace_s0
        env=$(echo "$run" | sed -E 's/^[^_]+_([a-z]+)_s[0-9]+$/\1/')
        id="srl_gym/$(echo "${env:0:1}" | tr a-z A-Z)${env:1}-v0"
        evaluate_model "$run" "$id" "$(label_of "${run%%_*}")" "${run##*_s}"
      done ;;
    report)
      $PY baselines/plot.py --runs "$RUNS" --out "$RES"   # copies the runs' progress.csv into results/
      $PY baselines/plot.py --runs "$RES" --out "$RES"    # every committed curve, also of runs not here
      for r in "$RUNS"/*/train.json; do cp "$r" "$RES/train_$(basename "$(dirname "$r")").json"; done
      $PY baselines/results.py --results "$RES" --out "$RES/table.md" --readme baselines/README.md --readme README.md ;;
    *) echo "unknown phase $1"; exit 2 ;;
  esac
}

if [ "${1:-}" = publish ]; then  # publish LABEL ENV-ID SEED: commit and evaluate a finished imitate.py run
  shift; publish "$@"
elif [ $# -eq 0 ]; then
  for p in eval_ref reach trace seeds assembly report; do phase "$p"; done
else
  for p in "$@"; do phase "$p"; done
fi
