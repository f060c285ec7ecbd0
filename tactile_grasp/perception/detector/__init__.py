"""Tactile contact detector: a compact YOLO-style CNN with soft-NMS (paper Sec. 3).

Modules: :mod:`.model` (network and input channels), :mod:`.loss` (paper Eqs. 7-10),
:mod:`.detector` (inference, checkpoints, shipped weights), :mod:`.single` (the
batch-1 network in numpy for ``Detector.detect``), :mod:`.data` (training and
test frames from the simulator or the dataset store), :mod:`.train` (training loop),
:mod:`.evaluate` (COCO mAP, P/R/F1, confusion, speed, hard vs soft NMS), :mod:`.verify`
(the line-profile verifier: hex-key edge vs Torx-key lobe), :mod:`.grip` (a pick-up's
pre-lift grip mean, the verifier's evidence with ``Detector.detect(frame, grip=)``).
"""

from .detector import CHECKPOINT_FORMAT, DEFAULT_WEIGHTS, PRETRAINED, Detections, Detector
from .grip import GripMean
from .loss import EncodedTargets, LossTerms, encode_targets, yolo_loss
from .model import ModelConfig, TactileYOLO, frame_channels
from .verify import (
    LineTable,
    LineVerifier,
    VerifierCall,
    build_line_table,
    register_line_table,
)

__all__ = [
    "CHECKPOINT_FORMAT",
    "DEFAULT_WEIGHTS",
    "PRETRAINED",
    "Detections",
    "Detector",
    "GripMean",
    "EncodedTargets",
    "LossTerms",
    "encode_targets",
    "yolo_loss",
    "ModelConfig",
    "TactileYOLO",
    "frame_channels",
    "LineTable",
    "LineVerifier",
    "VerifierCall",
    "build_line_table",
    "register_line_table",
]
