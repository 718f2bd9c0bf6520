"""cardem — the analysis side of the cardem simulator (docs/analysis.md).

Modules (import the one you need; none is loaded by `import cardem`):
  io          open a run: tissue, activation, probes, snapshots, metadata
  biomarkers  APD, activation, upstroke of a Vm trace (the apd module's rule)
  cv          conduction velocity of a plane wave
  psd         power spectra and dominant frequency (cardem-psd)
  tips        spiral tips (two methods), their tracks and rotors
  strain      the range of a strain field over tissue and time
  figures     the study figures of any run; png: tissue pictures
  pipeline    pipelines as YAML trees (--set, stimuli)
  xdmf, join, s2_search: the tools of the same names
Command-line tools: python3 -m cardem.cv | tips | figures | png | xdmf |
join | s2_search (each with --help).
"""
from .cli import UserError

__version__ = "0.1"
__all__ = ["UserError"]
