"""Blocks the master can step: the interface (``base``), CasADi model blocks, the field
block, signal blocks, and (in ``fmu_*``) FMU blocks."""

from cosim.blocks.base import Block, LogMessage, Parameter, Port, PortType, RollbackError, RunInfo, SymbolicBlock

__all__ = ["Block", "LogMessage", "Parameter", "Port", "PortType", "RollbackError", "RunInfo",
           "SymbolicBlock"]
