"""What a training is told to do: `[train]` of an experiment config as `TrainSettings`, each
value checked as the config is read (so a bad config fails before the data loads), with
why each setting exists and what it measured where it departs from the reference design.
The loop that follows them: `gaitrt_train.train`."""

from __future__ import annotations

from dataclasses import dataclass, field

from gaitrt.errors import ConfigError

from .losses import check_class_weight_power


@dataclass
class TrainSettings:
    epochs: int = 30  # 0: no training, the weights of [model] init_from exported as they are
    batch: int = 64
    lr: float = 4e-4
    patience: int = 5  # early stopping, epochs without a better validation loss
    lr_patience: int = 2
    lr_factor: float = 0.5
    seed: int = 0
    threads: int = 2
    warmup: int = 200  # streaming only: frames before the window
    loss_frames: int = 8  # streaming only: scored frames per window
    max_batches: int | None = None  # cap per epoch: a fresh random share of the windows each epoch
    # What early stopping and the learning-rate schedule watch on the validation set:
    # "loss", or "macro_f1" (a few confidently wrong windows of a noisy class can raise the
    # loss while every class gets better).
    monitor: str = "loss"
    # The inputs' normalisation, the model's first nodes: "minmax" (the reference: the
    # training extremes to [0, 1]) or "robust" (median and central spread, clipped; module
    # doc of `fit_normalisation`).
    normalisation: str = "minmax"
    # An exponential moving average of the weights (and batch-norm statistics) per batch,
    # validated, kept and exported instead of the last weights: None or 0 (the reference: the
    # weights as trained; 0 switches off a config's parent's) or the decay, e.g. 0.995 (about
    # two epochs of 100 batches).
    # Averaged weights sit in a flatter region of the loss, reported to generalise better to
    # unseen domains (Izmailov 2018, SWA; Cha 2021, SWAD). Measured with 0.995 on the six
    # leave-one-group-out folds of today's recipe, two seeds: mean frame macro-F1 0.783 / 0.754
    # against 0.741 / 0.806 (two seeds 0.768 against 0.773), the spread between the seeds per
    # fold 0.031 against 0.073; with the cosine schedule (below) 0.786 / 0.792, two seeds
    # 0.789, spread 0.025: adopted in people.toml (README, "Weight averaging, and which epoch is kept").
    weight_average: float | None = None
    # The class weights of the loss are (share of an even split / class's share) ** this:
    # 1 (the reference) weighs a class 20 times as rare 20 times as much; below 1 tempers
    # that, so that a rare class (quasi-static, jump) is not bought with false alarms on
    # the common ones in people never seen; 0 is no weighting. Measured with 0.5 on the six
    # leave-one-group-out folds, two seeds each: mean frame macro-F1 0.729 against 0.740
    # with 1 (with a full window behind: 0.810 against 0.788); 1 in every shipped config.
    class_weight_power: float = 1.0
    # The learning rate over the training: "plateau" (the reference: ReduceLROnPlateau on the
    # monitored value, early stopping, the best epoch's weights kept) or "cosine" (annealed
    # per batch from `lr` to 1% of it over `epochs`, every epoch trained, the last weights
    # kept). Why cosine was tried: validation here holds the training's own people, so it
    # saturates (0.9 to 0.98 macro-F1) and swings by up to 0.1 between epochs at a constant
    # rate; the best of those epochs is a noisy pick that says little about new people.
    # Measured on the six leave-one-group-out folds, one seed: mean frame macro-F1 0.722
    # against the plateau's 0.723 with the same seed and install (its trainings 0.715 to
    # 0.764). With the weights averaged (above), on today's recipe, two seeds: 0.789 against
    # the plateau's 0.773 (its early stops had kept first-epoch weights): cosine in people.toml.
    schedule: str = "plateau"
    # Distillation (Hinton et al. 2015): `gaitrt train` output folders of other trainings of
    # the same splits (other seeds, paths relative to the config), whose window models'
    # averaged probabilities on each training window are a second target beside its label,
    # with `distil_weight` of the loss. Why: the average of two trainings scores 0.02 to 0.03
    # above its members on people never seen (README, "CMU's mixed trials"), at twice the
    # per-frame cost; a student of it costs one model. Window models only; none in a shipped config.
    # Measured at 0.5 with two teachers on the six leave-one-group-out folds, one seed: mean
    # frame macro-F1 0.687 against its teachers' average 0.696 and the same recipe's 0.700.
    teachers: list[str] = field(default_factory=list)
    distil_weight: float = 0.5
    # How an epoch's windows are drawn: None (the reference: uniformly, so the source with
    # the most recordings sets what each class looks like: Bandai holds 86% of the labelled
    # real frames, 85 to 96% of the walking, jogging and standing) or "source" (within each class every source's windows together drawn as often
    # as another's, each class as often as before, so the class weights still hold; drawn with
    # replacement). Equal shares per training domain is the usual baseline of domain
    # generalisation (DomainBed's ERM: one batch share per domain, Gulrajani and Lopez-Paz 2021).
    # Measured on the six leave-one-group-out folds of today's recipe, two seeds: mean frame
    # macro-F1 0.807 / 0.808 against 0.786 / 0.792 (CMU fold 1 0.868 / 0.825 against 0.726 /
    # 0.764): "source" in people.toml. "none" switches a parent config's off.
    balance: str | None = None
    # With balance = "source": within a class each source's share of the draws proportional to
    # its window count to the power 1 - balance_power (1: equal shares; 0.5: by the square root
    # of its count, a tempered draw as in multilingual sampling, Conneau et al. 2020; 0: as
    # without balance). Why: with equal shares Bandai's standing, 85 to 96% of the standing
    # windows, is drawn a third of the time, and every draw of that recipe measured reads
    # Bandai's standing gestures as quasi-static work more often (docs/experiments.md, "A tempered draw by source").
    balance_power: float = 1.0
    # Parts of the network held as they start (weights and batch-norm statistics; the
    # streaming stage starts from a trained window file): none (the reference: every layer
    # trains) or some of FREEZABLE. Why: fine-tuning every layer moves the features a model
    # learned, better on the people it trains on and worse on others (Kumar et al. 2022,
    # "Fine-tuning can distort pretrained features and underperform out-of-distribution").
    # Measured on the streaming stage (["input", "blocks"], Rule F1, session 35): three folds
    # 0.718 against every layer's 0.708, all of Bandai held out 0.547 against 0.525 (three
    # seeds) but HDM05's bd 0.034 lower: not adopted, off in every shipped config.
    freeze: list[str] = field(default_factory=list)
    # Label smoothing of the training loss (Szegedy et al. 2016): each target puts this share of
    # its weight evenly on every class; 0 (the reference) is the one-hot target. Validation's
    # loss stays the one-hot one. Why: the labeller's borders between standing, quasi-static work
    # and walking, and a switch's first frames, are rules, not facts, and a model pushed to
    # certainty on them is certain on another lab's borderline frames too; smoothing is the
    # usual remedy for noisy labels (Lukasik et al. 2020). Measured at 0.1 on the six leave-one-group-out folds, seed 3:
    # mean frame macro-F1 0.7895 against 0.784 (every HDM05 actor and Bandai higher, both CMU halves lower; the rule asked
    # 0.794 to go on, docs/experiments.md "Label smoothing"): off in every shipped config.
    label_smoothing: float = 0.0
    extra: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        # Every value checked here, so that a bad config fails as it is read, not after the data has loaded.
        if isinstance(self.epochs, bool) or not isinstance(self.epochs, int) or self.epochs < 0:
            raise ConfigError(f"[train] epochs must be a whole number from 0 (the starting weights exported untrained), got {self.epochs!r}")
        if self.monitor not in MONITORS:
            raise ConfigError(f"[train] monitor must be 'loss' or 'macro_f1', got {self.monitor!r}")
        check_normalisation(self.normalisation)
        if self.weight_average == 0 and not isinstance(self.weight_average, bool):
            self.weight_average = None  # 0: off, also where a parent config turned it on
        if self.weight_average is not None:
            check_weight_average(self.weight_average)
        check_class_weight_power(self.class_weight_power)
        if self.schedule not in SCHEDULES:
            raise ConfigError(f"[train] schedule must be 'plateau' or 'cosine', got {self.schedule!r}")
        if isinstance(self.label_smoothing, bool) or not isinstance(self.label_smoothing, (int, float)) or not 0.0 <= self.label_smoothing < 1.0:
            raise ConfigError(f"[train] label_smoothing must be from 0 up to (not including) 1, got {self.label_smoothing!r}")
        if not 0.0 <= self.distil_weight <= 1.0:
            raise ConfigError(f"[train] distil_weight must be between 0 and 1, got {self.distil_weight}")
        if self.balance == "none":
            self.balance = None  # off, also where a parent config turned it on
        if self.balance not in BALANCES:
            raise ConfigError(f"[train] balance must be 'source' or 'none', got {self.balance!r}")
        if not 0.0 <= self.balance_power <= 1.0:
            raise ConfigError(f"[train] balance_power must be between 0 and 1, got {self.balance_power}")
        unknown = [part for part in self.freeze if part not in FREEZABLE]
        if unknown or len(set(self.freeze)) == len(FREEZABLE):
            raise ConfigError(f"[train] freeze names parts of {list(FREEZABLE)}, not all of them; got {list(self.freeze)!r}")


MONITORS = ("loss", "macro_f1")
SCHEDULES = ("plateau", "cosine")
BALANCES = (None, "source")
NORMALISATIONS = ("minmax", "robust")
FREEZABLE = ("input", "blocks", "head")  # GaitTCN's parts with weights, input to output


def check_normalisation(kind: str) -> None:
    if kind not in NORMALISATIONS:
        raise ConfigError(f"[train] normalisation must be 'minmax' or 'robust', got {kind!r}")


def check_weight_average(decay: float) -> None:
    if isinstance(decay, bool) or not isinstance(decay, (int, float)) or not 0.0 < decay < 1.0:
        raise ConfigError(f"[train] weight_average must be a decay between 0 and 1, got {decay!r}")
