//! Folder replacement: the new folder takes the old one's place and nothing is left behind.

use v2g::fsio::replace_dir;

#[test]
fn replace_dir_swaps_in_the_new_folder_and_removes_the_old() {
    let dir = tempfile::tempdir().unwrap();
    let (dest, staged) = (dir.path().join("checkpoint"), dir.path().join(".staging"));
    std::fs::create_dir(&dest).unwrap();
    std::fs::write(dest.join("model.bpk"), "old").unwrap();
    std::fs::create_dir(&staged).unwrap();
    std::fs::write(staged.join("model.bpk"), "new").unwrap();
    replace_dir(&staged, &dest).unwrap();
    assert_eq!(
        std::fs::read_to_string(dest.join("model.bpk")).unwrap(),
        "new"
    );
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert_eq!(left.len(), 1, "only the new folder remains");
    // Into an empty place: a plain move.
    let fresh = dir.path().join("fresh");
    std::fs::create_dir(&staged).unwrap();
    replace_dir(&staged, &fresh).unwrap();
    assert!(fresh.is_dir() && !staged.exists());
}
