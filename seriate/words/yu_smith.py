"""Yu & Smith (2007), "Rapid word learning under uncertainty via cross-situational statistics",
run with the child's word learner: 18 word-object pairs, each word heard 6 times; per training
trial M novel objects on the table and M words heard one after another in no particular order
(conditions 2x2, 3x3, 4x4: 54, 36 and 27 trials); then one K-alternative test per word.

Each subject is a fresh child with the default parameters (one parameter set for every
condition). Training: a display of the trial's objects for ``M * seconds_per_word`` seconds, the
words heard one per ``seconds_per_word`` slot, at its middle; the child's attention (saliency,
winner-take-all, inhibition of return) visits the objects meanwhile and its word learner
learns. Test: the target and K - 1 other trained objects, in random places, for ``test_time``;
the word is heard at the display's onset and gives the attention its response as a top-down cue
(eq. 5, the call-back cue of 5.4.1) where it exceeds ``words.recall_threshold`` (eq. 15's H);
the child chooses the object its focus dwells on longest while it hears the word. Nothing is learned at test.

All the subjects of a condition run together (:class:`CohortPerception`): they see their own
displays at the same ticks.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..model.config import ModelConfig
from .config import WordsConfig, YuSmithConfig, memory_tau
from .errors import WordsError
from .learner import WordLearner
from .perception import CohortPerception
from .stimuli import CameraDisplays, ground_truth_display, novel_objects

CONDITIONS = {"2x2": 2, "3x3": 3, "4x4": 4}
HUMAN = {"2x2": 0.88, "3x3": 0.76, "4x4": 0.53}  # Yu & Smith (2007), 4AFC; chance 0.25
_SYLLABLES = ("ba", "bo", "da", "di", "fe", "ga", "gu", "ki", "la", "lo", "ma", "mu", "ne", "pi",
              "po", "ra", "se", "ta", "ti", "vo", "wa", "zu")


def pseudowords(n: int, rng: np.random.Generator) -> list[str]:
    """n distinct two-syllable pseudo-words."""
    out: list[str] = []
    while len(out) < n:
        w = "".join(rng.choice(_SYLLABLES, 2))
        if w not in out:
            out.append(w)
    return out


def training_trials(pairs: int, reps: int, M: int, rng: np.random.Generator) -> list[list[int]]:
    """pairs * reps / M trials of M distinct pairs; every pair in exactly ``reps`` trials."""
    if (pairs * reps) % M:
        raise WordsError(f"{pairs} pairs x {reps} presentations cannot be dealt into trials of {M}")
    tokens = np.concatenate([rng.permutation(pairs) for _ in range(reps)])
    trials = tokens.reshape(-1, M)
    for _ in range(1000):  # repair trials holding a pair twice by swapping with another trial
        bad = [i for i, t in enumerate(trials) if len(set(t)) < M]
        if not bad:
            break
        i = bad[0]
        t = trials[i]
        k = next(j for j in range(M) if list(t).count(t[j]) > 1)
        for i2 in rng.permutation(len(trials)):
            for k2 in rng.permutation(M):
                a, b = trials[i, k], trials[i2, k2]
                if i2 != i and b not in trials[i] and a not in trials[i2]:
                    trials[i, k], trials[i2, k2] = b, a
                    break
            else:
                continue
            break
    if any(len(set(t)) < M for t in trials):
        raise WordsError("could not deal the training trials")  # pragma: no cover
    return [list(map(int, t)) for t in trials]


@dataclass
class Subject:
    index: int
    objects: list
    words: list[str]
    trials: list[list[int]]
    word_order: list[list[int]]  # per trial, the order its words are heard
    tests: list[tuple[int, list[int]]] = field(default_factory=list)  # (word, alternatives in place order)


def make_subject(seed: int, index: int, M: int, K: int, cfg: YuSmithConfig) -> Subject:
    """Subject ``index`` of seed ``seed``: its objects and words (the same in every condition),
    its training trials and tests for condition M."""
    base = np.random.default_rng([seed, index])
    objects = novel_objects(cfg.pairs, base)
    words = pseudowords(cfg.pairs, base)
    rng = np.random.default_rng([seed, index, M, K])
    trials = training_trials(cfg.pairs, cfg.repetitions, M, rng)
    placed = [list(rng.permutation(t)) for t in trials]  # the objects' places in the row
    order = [list(rng.permutation(t)) for t in trials]
    tests = []
    for w in rng.permutation(cfg.pairs):
        foils = rng.choice([j for j in range(cfg.pairs) if j != w], K - 1, replace=False)
        tests.append((int(w), [int(v) for v in rng.permutation(np.r_[w, foils])]))
    return Subject(index, objects, words, placed, order, tests)


def check_request(conditions: list[str], K: int, N: int, pairs: int) -> None:
    for c in conditions:
        if c not in CONDITIONS:
            raise WordsError(f"unknown condition {c!r}; conditions are {', '.join(CONDITIONS)}")
    if not conditions:
        raise WordsError("no condition given; conditions are " + ", ".join(CONDITIONS))
    if K < 2 or K > pairs:
        raise WordsError(f"--alternatives {K}: a test needs 2 to {pairs} choices (the number of objects)")
    if N < 1:
        raise WordsError(f"--subjects {N}: at least one subject")


@dataclass
class ConditionResult:
    condition: str
    rows: list[dict]  # one per test trial
    learners: WordLearner  # the cohort's learned state (word j names object j)
    subjects: list[Subject]

    def child(self, s: int) -> WordLearner:
        """Subject s's learner, with its own word forms and object names."""
        one = self.learners.child(s)
        one.words = list(self.subjects[s].words)
        one.object_ids = [o.name for o in self.subjects[s].objects]
        return one

    def subject_accuracy(self) -> np.ndarray:
        subj = sorted({r["subject"] for r in self.rows})
        return np.array([np.mean([r["correct"] for r in self.rows if r["subject"] == s]) for s in subj])

    def summary(self) -> dict:
        acc = self.subject_accuracy()
        mean = float(acc.mean())
        half = float(t_quantile(len(acc)) * acc.std(ddof=1) / np.sqrt(len(acc))) if len(acc) > 1 else float("nan")
        lo, hi = max(mean - half, 0.0), min(mean + half, 1.0)  # a proportion's interval stays in [0, 1]
        return {"accuracy": round(mean, 4), "ci95": [round(lo, 4), round(hi, 4)]}


def t_quantile(n: int) -> float:
    """The 97.5 % quantile of Student's t with n - 1 degrees of freedom."""
    try:
        from scipy.stats import t

        return float(t.ppf(0.975, n - 1))
    except ImportError:  # pragma: no cover
        return 1.96


def run_condition(condition: str, N: int, K: int, seed: int, source: str = "ground_truth",
                  words_cfg: WordsConfig | None = None, model_cfg: ModelConfig | None = None,
                  cfg: YuSmithConfig | None = None, camera_cfg=None) -> ConditionResult:
    """Train and test N subjects in one condition."""
    words_cfg, model_cfg, cfg = words_cfg or WordsConfig(), model_cfg or ModelConfig(), cfg or YuSmithConfig()
    M = CONDITIONS[condition]
    check_request([condition], K, N, cfg.pairs)
    subjects = [make_subject(seed, i, M, K, cfg) for i in range(N)]
    n = cfg.pairs
    ids = tuple(f"obj{j}" for j in range(n))
    dt = 1.0 / cfg.fps
    tau = memory_tau(model_cfg, words_cfg, dt)
    perception = CohortPerception(model_cfg, N, n)
    learner = WordLearner(words_cfg, ids, N, tuple(f"w{j}" for j in range(n)))  # word j names object j
    cams = [CameraDisplays(s.objects, camera_cfg) for s in subjects] if source == "camera" else None

    def frame(s: int, shown: list[int], t: float):
        if cams is not None:
            return cams[s].display(shown, t)
        return ground_truth_display(subjects[s].objects, shown, t, camera_cfg)

    try:
        t = 0.0
        trial_ticks = int(round(M * cfg.seconds_per_word * cfg.fps))
        slot = cfg.seconds_per_word
        for k in range(len(subjects[0].trials)):  # training
            start = t
            perception.set_displays([frame(s, sub.trials[k], t) for s, sub in enumerate(subjects)])
            onsets = [start + (j + 0.5) * slot - 0.5 * words_cfg.word_duration for j in range(M)]
            nxt = 0
            for _ in range(trial_ticks):
                while nxt < M and t >= onsets[nxt] - 1e-9:
                    learner.hear(np.array([sub.word_order[k][nxt] for sub in subjects]), t)
                    nxt += 1
                V_SA_O, V_OR, V_E = perception.step(t)
                learner.step(t, dt, tau, V_SA_O, V_OR, V_E)
                t += dt
        rows = []
        test_ticks = int(round(cfg.test_time * cfg.fps))
        hear_ticks = max(1, int(round(words_cfg.word_duration * cfg.fps)))
        for q in range(cfg.pairs):  # test
            alts = [sub.tests[q][1] for sub in subjects]
            perception.set_displays([frame(s, a, t) for s, a in enumerate(alts)])
            word = np.array([sub.tests[q][0] for sub in subjects])
            learner.rest()  # the word units at rest before each test word
            learner.hear(word, t)
            referents = learner.referents(perception.V_E, np.arange(n))  # (N, W, n), static display
            dwell = np.zeros((N, n))
            for i in range(test_ticks):
                learner.step(t, dt, tau, None, None, None, learn=False)
                R = np.einsum("sw,swn->sn", learner.V, referents)  # the heard word's cue on each object
                cue = np.where(perception.visible, learner.top_down(R), 0.0)  # eq. 5 with eq. 15's H
                V_SA_O, _, _ = perception.step(t, top_down=cue)
                if i < hear_ticks:
                    dwell += V_SA_O
                t += dt
            choice = np.argmax(dwell, axis=1)
            for s, sub in enumerate(subjects):
                w = int(word[s])
                rows.append({
                    "condition": condition, "subject": sub.index, "seed": seed, "word": sub.words[w],
                    "target": sub.objects[w].name, "alternatives": " ".join(sub.objects[a].name for a in alts[s]),
                    "choice": sub.objects[int(choice[s])].name, "correct": int(choice[s] == w),
                })
    finally:
        for c in cams or ():
            c.close()
    return ConditionResult(condition, rows, learner, subjects)
