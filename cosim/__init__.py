"""hpf-cosim: co-simulation of robots guided by harmonic potential fields.

Subpackages: ``cosim.model`` (Modelica-style declarations), ``cosim.models``
(registry of the model library), ``cosim.fields`` (HPF guidance), the master,
linearization, FMU export and studies.
"""

__version__ = "0.1.0"
