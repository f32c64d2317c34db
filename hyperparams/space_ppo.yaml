# A search space for `python train.py sweep --space hyperparams/space_ppo.yaml --trials 16`:
# {concern: {field: {kind: values}}}, kinds uniform / loguniform / randint (ends included) / choice.
ppo:
  learning_rate: {loguniform: [3.0e-5, 1.0e-3]}
  n_epochs: {randint: [3, 10]}
  gamma: {uniform: [0.98, 0.999]}
  ent_coef: {choice: [0.0, 0.001, 0.01]}
