"""RecurrentPPO's ``MlpLstmPolicy`` with each training sequence through the LSTM in one call.

sb3-contrib's :class:`~sb3_contrib.common.recurrent.policies.RecurrentActorCriticPolicy` steps its LSTM one
time step at a time, in a Python loop, as soon as a batch holds an episode start; in PPO's update nearly
every minibatch holds one where episodes end within a rollout (the family's do), so the update runs its
actor's and its critic's LSTM a step at a time over sequences of up to ``n_steps``, forwards and backwards.  That loop, not the
physics, is what made the campaign's RecurrentPPO cost 3-4x PPO per step (``docs/generalist.md``).

In a minibatch, sb3-contrib's ``RecurrentRolloutBuffer`` cuts the data into sequences at every episode start
and every change of world, and pads them with zeros at their ends: an episode start can only be a sequence's
first step.  Resetting the state there (sb3-contrib multiplies the state by ``1 - episode_start`` before the
step) is then resetting the sequence's initial state, after which the whole sequence can go through torch's
LSTM in one call.  :class:`SequenceLstmPolicy` does that, and falls back on sb3-contrib's loop for a batch
with an episode start after a sequence's first step (none of the buffer's; a caller's own batch may).  The
computation is the same; the rounding of a training step is not (torch's LSTM forms the input's projection
for all the steps in one matrix product, and its gradient in one sum), so a run trained with it drifts from
one trained with sb3-contrib's loop as runs on two machines do.  Acting (sequences of one step: collecting a
rollout, evaluating) gives the same numbers to the last bit (tested on the CPU).

:func:`snake_gym.zoo.run_settings` gives it to RecurrentPPO for the entries' ``policy: MlpLstmPolicy``, so
``scripts/train.py``, the sweeps and the campaign train with it; a model saved with it records this class,
and loads wherever snake_gym imports.  The measured effect is ``scripts/benchmark_recurrent.py``'s (sb3-contrib's
issue 113 reports the same loop as RecurrentPPO's bottleneck).
"""

from __future__ import annotations

import torch as th
from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy


class SequenceLstmPolicy(RecurrentActorCriticPolicy):
    """sb3-contrib's ``MlpLstmPolicy`` (:class:`RecurrentActorCriticPolicy`), its LSTMs run over whole
    sequences (module docstring)."""

    @staticmethod
    def _process_sequence(features: th.Tensor, lstm_states: tuple[th.Tensor, th.Tensor],
                          episode_starts: th.Tensor, lstm: th.nn.LSTM) -> tuple[th.Tensor, tuple[th.Tensor, th.Tensor]]:
        n_seq = lstm_states[0].shape[1]
        # (n_seq * length, features) -> (length, n_seq, features); the starts likewise (length, n_seq)
        sequences = features.reshape((n_seq, -1, lstm.input_size)).swapaxes(0, 1)
        starts = episode_starts.reshape((n_seq, -1)).swapaxes(0, 1)
        if bool(th.any(starts[1:] != 0.0)):  # an episode starts inside a sequence: step by step
            return RecurrentActorCriticPolicy._process_sequence(features, lstm_states, episode_starts, lstm)
        keep = (1.0 - starts[0]).view(1, n_seq, 1)  # the state reset where a sequence begins an episode
        out, states = lstm(sequences, (keep * lstm_states[0], keep * lstm_states[1]))
        return th.flatten(out.transpose(0, 1), start_dim=0, end_dim=1), states


__all__ = ["SequenceLstmPolicy"]
