"""Blocks the master can step: the interface (``base``), CasADi model blocks, the field
block, signal blocks, and (in ``fmu_*``) FMU blocks."""

from cosim.blocks.base import Block, Context, LogMessage, Parameter, Port, PortType, RollbackError, RunInfo, SymbolicBlock

__all__ = ["Block", "Context", "LogMessage", "Parameter", "Port", "PortType", "RollbackError", "RunInfo",
           "SymbolicBlock"]
