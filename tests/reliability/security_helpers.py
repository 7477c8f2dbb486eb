"""Certificates (openssl, throw-away, loopback only) and Zenoh TLS / access-control settings."""

from __future__ import annotations

import subprocess
from pathlib import Path
from typing import Any

#: every message kind Zenoh's access control filters
ALL_MESSAGES = [
    "put", "delete", "declare_subscriber", "query", "declare_queryable", "reply",
    "liveliness_token", "declare_liveliness_subscriber", "liveliness_query",
]  # fmt: skip


def _openssl(*args: str) -> None:
    subprocess.run(["openssl", *args], check=True, capture_output=True, timeout=30)


def make_certs(folder: Path, names: list[str]) -> Path:
    """A CA and one certificate per name (CN=name, valid for 127.0.0.1 and localhost)."""
    ec = ["-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes"]
    _openssl("req", "-x509", *ec, "-keyout", str(folder / "ca.key"), "-out",
             str(folder / "ca.pem"), "-days", "1", "-subj", "/CN=aiorobo-test-ca")  # fmt: skip
    ext = folder / "san.cnf"
    ext.write_text("subjectAltName=IP:127.0.0.1,DNS:localhost\n")
    for name in names:
        key, csr, pem = (folder / f"{name}.{s}" for s in ("key", "csr", "pem"))
        _openssl("req", *ec, "-keyout", str(key), "-out", str(csr), "-subj", f"/CN={name}")
        _openssl("x509", "-req", "-in", str(csr), "-CA", str(folder / "ca.pem"), "-CAkey",
                 str(folder / "ca.key"), "-CAcreateserial", "-out", str(pem), "-days", "1",
                 "-extfile", str(ext))  # fmt: skip
    return folder


def tls_settings(certs: Path, name: str) -> dict[str, Any]:
    """Mutual TLS with the certificate of ``name`` (for listening and for connecting)."""
    prefix = "transport/link/tls/"
    return {
        prefix + "root_ca_certificate": str(certs / "ca.pem"),
        prefix + "listen_certificate": str(certs / f"{name}.pem"),
        prefix + "listen_private_key": str(certs / f"{name}.key"),
        prefix + "connect_certificate": str(certs / f"{name}.pem"),
        prefix + "connect_private_key": str(certs / f"{name}.key"),
        prefix + "enable_mtls": True,
        prefix + "verify_name_on_connect": True,
    }


def access_control(trusted: list[str], others_may: list[str]) -> dict[str, Any]:
    """Deny by default; certificates named in ``trusted`` may do anything, every other
    certificate of the CA only what touches the key expressions ``others_may``."""
    return {
        "enabled": True,
        "default_permission": "deny",
        "rules": [
            {
                "id": "everything",
                "messages": ALL_MESSAGES,
                "flows": ["ingress", "egress"],
                "permission": "allow",
                "key_exprs": ["**", "@ros2_lv/**"],
            },
            {
                "id": "public",
                "messages": ALL_MESSAGES,
                "flows": ["ingress", "egress"],
                "permission": "allow",
                "key_exprs": others_may,
            },
        ],
        "subjects": [
            {"id": "trusted", "cert_common_names": trusted},
            {"id": "anyone", "link_protocols": ["tls"]},
        ],
        "policies": [
            {"id": "trusted_all", "rules": ["everything"], "subjects": ["trusted"]},
            {"id": "anyone_public", "rules": ["public"], "subjects": ["anyone"]},
        ],
    }
