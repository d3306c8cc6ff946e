"""Calling C functions by address from compiled code: re-exported from :mod:`avsc.control.native`.

The intrinsics live with the controller side, whose OSC calls ``mj_forward`` on its own
estimated model; the plants step MuJoCo with the same ones.
"""
from __future__ import annotations

from ...control.native import address_to_voidptr, call_void_pp, voidptr_to_address

__all__ = ["address_to_voidptr", "call_void_pp", "voidptr_to_address"]
