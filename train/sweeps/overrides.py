"""A sweep's overrides: applied to the base hyperparameters (:func:`apply_overrides`), taken from a Tune trial's
config (:func:`trial_overrides`), the differences from the base yml, and the ``python -m train`` command a trial
amounts to (:func:`train_command`)."""
from __future__ import annotations

import yaml

from .. import config as cfgmod
from .spec import SweepError

__all__ = ["apply_overrides", "trial_overrides", "hyperparams_diff", "env_kwargs_diff", "train_command",
           "ACTIVATIONS"]


class _Sym:
    """A name inside a policy_kwargs string (``nn.Tanh``) kept as text."""

    def __init__(self, text: str):
        self.text = text

    def __repr__(self) -> str:
        return self.text


class _NN:
    def __getattr__(self, k: str) -> _Sym:
        if k.startswith("_"):
            raise AttributeError(k)
        return _Sym(f"nn.{k}")

ACTIVATIONS = {"tanh": "nn.Tanh", "relu": "nn.ReLU", "elu": "nn.ELU", "leaky_relu": "nn.LeakyReLU"}


def _policy_kwargs_dict(text: str | dict | None) -> dict:
    """A zoo policy_kwargs string -> dict with nn.<X> kept as symbols (validated like train.config does)."""
    if text is None:
        return {}
    if isinstance(text, dict):
        return dict(text)
    import ast
    cfgmod.parse_policy_kwargs(text)  # the same safety check as training
    tree = ast.parse(text, mode="eval")
    return eval(compile(tree, "<policy_kwargs>", "eval"), {"__builtins__": {}, "dict": dict, "nn": _NN()})


def _policy_kwargs_str(d: dict) -> str:
    def fmt(v):
        if isinstance(v, str) and v in ACTIVATIONS:
            return ACTIVATIONS[v]
        return repr(v)
    return "dict(" + ", ".join(f"{k}={fmt(v)}" for k, v in d.items()) + ")"


def _short(name: str) -> str:
    return name.rsplit(".", 1)[-1]


def apply_overrides(algo: str, env_id: str, conf_file: str | None, overrides: dict) -> tuple[dict, dict]:
    """(hyperparams, env_kwargs) of the base yml with a trial's overrides applied.

    Keys: ``env_kwargs.<k>``; ``policy_kwargs.<k>`` (merged into the zoo string;
    ``activation_fn`` takes tanh | relu | elu | leaky_relu); ``env_wrapper.<Wrapper>.<k>``
    (the wrapper of that class name in the yml's env_wrapper list; appended if absent);
    anything else is a hyperparameter of the algorithm or a zoo key.

    Raises
    ------
    SweepError : an unknown hyperparameter or wrapper (the valid ones listed).
    """
    from agents.wrappers import WRAPPERS
    try:
        hp, env_kwargs = cfgmod.load_hyperparams(algo, env_id, conf_file)
    except (ValueError, FileNotFoundError) as e:
        raise SweepError(str(e)) from None
    valid_hp = _valid_hyperparams(algo)
    pk = None
    spec = None
    for key, value in overrides.items():
        parts = key.split(".")
        if parts[0] == "env_kwargs" and len(parts) == 2:
            env_kwargs[parts[1]] = value
        elif parts[0] == "policy_kwargs" and len(parts) == 2:
            valid_pk = _valid_policy_kwargs(algo, hp.get("policy", "MlpPolicy"))
            if parts[1] not in valid_pk:
                raise SweepError(f"override {key!r}: {parts[1]!r} is not a keyword of {algo}'s policy; valid: "
                                 f"{sorted(valid_pk)}")
            pk = _policy_kwargs_dict(hp.get("policy_kwargs")) if pk is None else pk
            pk[parts[1]] = value
        elif parts[0] == "env_wrapper" and len(parts) == 3:
            from agents.wrappers import normalize_spec
            spec = normalize_spec(hp.get("env_wrapper")) if spec is None else spec
            full = [n for n in WRAPPERS if _short(n) == parts[1] or n == parts[1]]
            if not full:
                raise SweepError(f"override {key!r}: unknown wrapper {parts[1]!r}; valid: "
                                 f"{sorted(_short(n) for n in WRAPPERS)}")
            for name, kw in spec:
                if name == full[0]:
                    kw[parts[2]] = value
                    break
            else:
                spec.append((full[0], {parts[2]: value}))
        elif len(parts) == 1 and key in valid_hp:
            hp[key] = value
        else:
            raise SweepError(f"override {key!r} is not a hyperparameter of {algo} nor env_kwargs.<k>, "
                             f"policy_kwargs.<k>, env_wrapper.<Wrapper>.<k>; hyperparameters: {sorted(valid_hp)}")
    if pk is not None:
        hp["policy_kwargs"] = _policy_kwargs_str(pk)
    if spec is not None:
        hp["env_wrapper"] = [{n: kw} if kw else n for n, kw in spec]
    return hp, env_kwargs


def _valid_policy_kwargs(algo: str, policy: str) -> set[str]:
    import inspect
    from agents.algos import algo_class
    cls = algo_class(algo).policy_aliases.get(policy)
    if cls is None:
        raise SweepError(f"{algo}: unknown policy {policy!r}")
    return set(inspect.signature(cls.__init__).parameters) - {"self", "observation_space", "action_space",
                                                               "lr_schedule"}


def _valid_hyperparams(algo: str) -> set[str]:
    import inspect
    from agents.algos import algo_class
    params = set(inspect.signature(algo_class(algo).__init__).parameters)
    params -= {"self", "env", "policy", "seed", "device", "verbose", "tensorboard_log", "_init_setup_model"}
    return params | set(cfgmod.ZOO_KEYS) - {"n_timesteps"}


def trial_overrides(config: dict) -> dict:
    """A Tune trial config -> its overrides (choice labels mapped to their values)."""
    labels = config.get("__labels__", {})
    out = dict(config.get("__fixed__", {}))
    for k, v in config.items():
        if k.startswith("__") or k in ("algo", "env_id", "seed", "seeds"):
            continue
        out[k] = labels[k][v] if k in labels else v
    return out


def hyperparams_diff(algo, env_id, conf_file, hp: dict) -> dict:
    """The hyperparameters of ``hp`` that differ from the base yml's (the trial's --hyperparams)."""
    base, _ = cfgmod.load_hyperparams(algo, env_id, conf_file)
    return {k: v for k, v in hp.items() if base.get(k, object()) != v}


def env_kwargs_diff(algo, env_id, conf_file, env_kwargs: dict) -> dict:
    """The env kwargs of ``env_kwargs`` that differ from the base yml's (the trial's --env-kwargs)."""
    _, base = cfgmod.load_hyperparams(algo, env_id, conf_file)
    return {k: v for k, v in env_kwargs.items() if base.get(k, object()) != v}


def _cli_value(v) -> str:
    if isinstance(v, str):
        text = yaml.safe_dump(v, default_style="'", width=10 ** 9).strip()
    else:
        text = yaml.safe_dump(v, default_flow_style=True, width=10 ** 9).strip()
    return text[:-4].strip() if text.endswith("\n...") else text


def train_command(algo, env_id, seed, timesteps, conf_file, hp_diff, ekw_diff, eval_freq, eval_episodes,
                  out, eval_randomize: bool = False) -> str:
    """The ``python -m train`` command that reproduces a trial (same seed, overrides and schedule; one seed of a
    trial over several tuning seeds)."""
    import shlex
    parts = ["python", "-m", "train", "--algo", algo, "--env", env_id, "--seed", str(seed), "--timesteps",
             str(timesteps), "--eval-freq", str(eval_freq), "--eval-episodes", str(eval_episodes),
             "--save-freq", str(eval_freq), "--no-progress-bar", "--out", str(out)]
    if eval_randomize:
        parts += ["--eval-randomize"]
    if conf_file:
        parts += ["--conf-file", str(conf_file)]
    if hp_diff:
        parts += ["--hyperparams"] + [f"{k}:{_cli_value(v)}" for k, v in hp_diff.items()]
    if ekw_diff:
        parts += ["--env-kwargs"] + [f"{k}:{_cli_value(v)}" for k, v in ekw_diff.items()]
    return " ".join(shlex.quote(p) for p in parts)
