"""Tooling above the simulator, the detector and the agents: the jobs a user runs and the scripts
that regenerate the docs.

- ``cli``: the ``mine-nav`` command (its subcommands are the packages' own command lines);
- ``training``: ``train.py``, the main job, ``compare`` and ``sweep``; ``experiments``: the same on
  Ray Tune; ``statistics``: interquartile means and bootstrap intervals over seeds;
- ``reproduce`` and ``openings``: the paper's tables and the openings judge on simulated scenes;
- ``families``, ``envdoc``: the families' picture and ``docs/env.md``, from the code;
- ``fingerprint``: digests of env streams, to show a refactoring changes no behaviour.
"""
