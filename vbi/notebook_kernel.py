"""The notebook kernel: the venv's ``python3`` kernel, talking over local IPC sockets.

ipykernel warns once per kernel start ("[IPKernelApp] WARNING | Kernel is running over TCP
without encryption"), i.e. once per notebook of ``make book``/``make execute`` and once per
point of ``vbi sweep``.  The kernels run on this machine, so TCP is not needed at all: the
provisioner :class:`IpcProvisioner` launches the kernel exactly as jupyter_client's
``LocalProvisioner`` does, but over ZeroMQ ``ipc://`` sockets in a private temporary
directory (mode 0700, removed when the kernel ends).  The kernel then has nothing to warn
about, and no TCP port on localhost is open to other users of the machine.

How the tools find it: ``make setup`` runs ``python -m vbi.notebook_kernel install``, which
writes the venv's ``share/jupyter/kernels/python3/kernel.json`` (the kernelspec every
chapter names, and papermill/myst-nb/jupyter-execute/nbval start) with
``metadata.kernel_provisioner.provisioner_name = "vbi-ipc"``; the name resolves through the
``jupyter_client.kernel_provisioners`` entry point in ``pyproject.toml``.  The Makefile sets
``JUPYTER_PREFER_ENV_PATH=1`` so this kernelspec wins over any in ``~/.local``.  On a
platform without IPC sockets (Windows) the provisioner falls back to TCP with CurveZMQ
encryption when pyzmq supports it, which also silences the warning.
"""
from __future__ import annotations

import json
import os
import shutil
import sys
import tempfile
from pathlib import Path
from typing import Any

from jupyter_client.provisioning import LocalProvisioner

__all__ = ["PROVISIONER_NAME", "IpcProvisioner", "kernel_spec", "install", "main"]

PROVISIONER_NAME = "vbi-ipc"
KERNEL_NAME = "python3"


class IpcProvisioner(LocalProvisioner):  # type: ignore[misc]
    """jupyter_client's local provisioner with the kernel's sockets on ``ipc://`` paths.

    Notes
    -----
    The socket paths are ``<tmp>/vbi-kernel-XXXX/k-<port>`` (short: ZeroMQ limits IPC paths
    to about 107 characters); the directory is kept over kernel restarts and removed on the
    final cleanup.
    """

    _ipc_dir: str | None = None

    async def pre_launch(self, **kwargs: Any) -> dict[str, Any]:
        """Switch the kernel manager to IPC (or encrypted TCP), then launch as usual."""
        km = self.parent
        if km is not None and km.transport == "tcp":
            if os.name == "posix":
                if self._ipc_dir is None:
                    self._ipc_dir = tempfile.mkdtemp(prefix="vbi-kernel-")
                km.cache_ports = False
                km.transport = "ipc"
                km.ip = os.path.join(self._ipc_dir, "k")
            else:  # pragma: no cover - no IPC transport on Windows
                import zmq
                if zmq.has("curve"):
                    kwargs.setdefault("transport_encryption", "auto")
        return await super().pre_launch(**kwargs)

    async def cleanup(self, restart: bool = False) -> None:
        """Clean up as the local provisioner does; remove the socket directory at the end."""
        await super().cleanup(restart=restart)
        if not restart and self._ipc_dir is not None:
            shutil.rmtree(self._ipc_dir, ignore_errors=True)
            self._ipc_dir = None


def kernel_spec() -> dict[str, Any]:
    """The kernelspec (``kernel.json`` contents) of the venv's ``python3`` kernel.

    Returns
    -------
    dict
        ipykernel's own spec (argv ``python -m ipykernel_launcher -f {connection_file}``,
        which jupyter_client runs with the venv's interpreter) plus the provisioner.
    """
    from ipykernel.kernelspec import get_kernel_dict

    spec = get_kernel_dict()
    spec["argv"][0] = "python"  # jupyter_client runs "python" as its own sys.executable
    spec.setdefault("metadata", {})["kernel_provisioner"] = {
        "provisioner_name": PROVISIONER_NAME, "config": {}}
    return spec


def install(prefix: str | os.PathLike[str] = sys.prefix) -> Path:
    """Write the kernelspec into ``<prefix>/share/jupyter/kernels/python3``.

    Parameters
    ----------
    prefix : path
        The environment's prefix (default: the running interpreter's, i.e. the venv).

    Returns
    -------
    pathlib.Path
        The kernel.json written (atomically).
    """
    from .files import atomic_write

    path = Path(prefix) / "share" / "jupyter" / "kernels" / KERNEL_NAME / "kernel.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, json.dumps(kernel_spec(), indent=1) + "\n")
    return path


def main(argv: list[str] | None = None) -> int:
    """``python -m vbi.notebook_kernel install``: install the kernelspec into this venv."""
    argv = sys.argv[1:] if argv is None else argv
    if argv != ["install"]:
        print("usage: python -m vbi.notebook_kernel install", file=sys.stderr)
        return 2
    print(f"vbi: kernelspec {install()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
