"""vbi.notebook_kernel: the python3 kernelspec starts kernels over IPC, without the TCP warning."""
import json
import os
import subprocess

import pytest
from jupyter_client import KernelManager

from vbi import notebook_kernel


def test_kernelspec_names_the_provisioner(tmp_path):
    path = notebook_kernel.install(tmp_path)
    assert path == tmp_path / "share" / "jupyter" / "kernels" / "python3" / "kernel.json"
    spec = json.loads(path.read_text())
    assert spec["argv"][:3] == ["python", "-m", "ipykernel_launcher"]
    assert spec["metadata"]["kernel_provisioner"]["provisioner_name"] == "vbi-ipc"


@pytest.mark.skipif(os.name != "posix", reason="IPC sockets need a POSIX system")
def test_kernel_runs_over_ipc_and_does_not_warn(tmp_path, monkeypatch):
    notebook_kernel.install(tmp_path)
    monkeypatch.setenv("JUPYTER_PATH", str(tmp_path / "share" / "jupyter"))
    km = KernelManager(kernel_name="python3")
    log = tmp_path / "kernel-stderr.txt"
    with open(log, "wb") as err:
        km.start_kernel(stderr=err, stdout=subprocess.DEVNULL)
    try:
        assert type(km.provisioner).__name__ == "IpcProvisioner"
        info = km.get_connection_info()
        assert info["transport"] == "ipc" and os.path.isdir(os.path.dirname(info["ip"]))
        kc = km.client()
        kc.start_channels()
        kc.wait_for_ready(timeout=60)
        reply = kc.execute_interactive("x = 6 * 7", timeout=60)
        assert reply["content"]["status"] == "ok"
        kc.stop_channels()
    finally:
        km.shutdown_kernel(now=False)
    assert "without encryption" not in log.read_text()
    assert not os.path.exists(os.path.dirname(info["ip"]))     # socket directory removed
