from rigcheck.fingerprint import digest, fingerprints, identity


def d(code, site, kind=None, message="m"):
    return {"code": code, "site": site, "data": {"kind": kind} if kind else {}, "message": message}


def test_identity_ignores_message_vertices_and_time():
    a = d("SKN001", {"pointer": "/meshes/0", "vertices": [1, 2], "time": 0.5}, "sum", "3 vertices")
    b = d("SKN001", {"pointer": "/meshes/0", "vertices": [7], "time": 1.5}, "sum", "9 vertices")
    assert fingerprints("a.glb", [a]) == fingerprints("a.glb", [b])


def test_code_kind_site_and_file_tell_apart():
    base = d("SKN001", {"pointer": "/meshes/0"}, "sum")
    others = [
        d("SKN002", {"pointer": "/meshes/0"}, "sum"),
        d("SKN001", {"pointer": "/meshes/0"}, "negative"),
        d("SKN001", {"pointer": "/meshes/1"}, "sum"),
        d("SKN001", {"pointer": "/meshes/0", "joint": "hip"}, "sum"),
        d("SKN001", {"pointer": "/meshes/0", "node": "/nodes/3"}, "sum"),
    ]
    fp = fingerprints("a.glb", [base])[0]
    assert all(fingerprints("a.glb", [o])[0] != fp for o in others)
    assert fingerprints("b.glb", [base])[0] != fp


def test_object_counts_only_without_a_locator():
    named = d("RIG001", {"object": "skin 'A'"})
    renamed = d("RIG001", {"object": "skin 'B'"})
    assert fingerprints("f.fbx", [named]) != fingerprints("f.fbx", [renamed])
    located = d("RIG001", {"pointer": "/skins/0", "object": "skin 'A'"})
    relocated = d("RIG001", {"pointer": "/skins/0", "object": "skin 'B'"})
    assert fingerprints("f.glb", [located]) == fingerprints("f.glb", [relocated])


def test_repeated_identity_gets_occurrence_numbers():
    x = d("CLP012", {"pointer": "/animations/0/channels/1"}, "pop")
    fps = fingerprints("a.glb", [x, x, x])
    assert len(set(fps)) == 3
    ident = identity("CLP012", x["site"], x["data"])
    assert fps == [digest("a.glb", ident, n) for n in range(3)]
    assert len(fps[0]) == 32 and int(fps[0], 16) >= 0
