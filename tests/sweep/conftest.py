"""The S3-compatible server the Zarr store tests write to, and store locations."""

import os
import uuid

import pytest
from sweep_helpers import S3Server


@pytest.fixture(scope="session")
def s3(tmp_path_factory):
    """moto's standalone S3 server on loopback for the whole session, with the real s3fs
    client pointed at it through ``AWS_*`` variables (inherited by subprocesses)."""
    server = S3Server(tmp_path_factory.mktemp("s3"))
    saved = {k: os.environ.get(k) for k in server.env}
    os.environ.update(server.env)
    try:
        server.filesystem().mkdir(server.bucket)
        yield server
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
        server.close()


@pytest.fixture(params=["local", "s3"])
def zarr_location(request, tmp_path):
    """A new Zarr store location: a local ``.zarr`` folder, or a key on the S3 server."""
    if request.param == "local":
        return str(tmp_path / "sweep.zarr")
    return request.getfixturevalue("s3").url(f"{uuid.uuid4().hex[:12]}/sweep.zarr")
