//! Pushing, publishing and serving skills over real Zenoh sessions on loopback, on SQLite
//! files; the store-level cycle also runs against PostgreSQL.

mod common;

use common::*;
use kb_client::{KbClient, SkillFeed, VersionedSet};
use kb_store::Store;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_fresh_store_serves_the_shipped_set_and_a_valid_push_becomes_version_2() {
    let dir = tempfile::tempdir().unwrap();
    let keys = keys("push-valid");
    let (kb_session, endpoint) = listener().await;
    let kb = start_kb(&kb_session, &keys, &sqlite_url(dir.path())).await;
    let cell = connector(&endpoint).await;
    let mut feed = SkillFeed::start(&cell, &keys).await.unwrap();
    let first = within("the shipped set", feed.changed()).await.unwrap();
    assert_eq!(first.versions()["constants"], 1);
    assert_eq!(first.hash, kb.current().await.hash);

    let client = KbClient::new(cell.clone(), keys.clone());
    let reply = client
        .push(&push_of(&[("constants.xml", constants_v2())]))
        .await
        .unwrap();
    let skills = accepted(&reply);
    assert_eq!(skills.len(), 1);
    assert_eq!(
        (skills[0].name.as_str(), skills[0].version),
        ("constants", 2)
    );

    // Published: the feed gets the new set, which has the new constant.
    let next = within("version 2 on the feed", feed.changed())
        .await
        .unwrap();
    assert_eq!(next.versions()["constants"], 2);
    assert!(next.set.constant("SPARE").is_some());
    // Stored: both versions are there, and the queryable serves each.
    let versions = kb.store().versions("constants").await.unwrap();
    assert_eq!(
        versions.iter().map(|v| v.version).collect::<Vec<_>>(),
        [1, 2]
    );
    assert_eq!(versions[1].origin, "test");
    let listed = client.list().await.unwrap();
    let constants = listed.iter().find(|d| d.name == "constants").unwrap();
    assert_eq!(constants.version, 2);
    let v1 = client.show("constants", Some(1)).await.unwrap().unwrap();
    assert_eq!(v1.xml, shipped("constants.xml"));
    assert_eq!(client.versions("constants").await.unwrap().len(), 2);
    // Pushing the same text again stores nothing new.
    let again = client
        .push(&push_of(&[("constants.xml", constants_v2())]))
        .await
        .unwrap();
    assert_eq!(accepted(&again)[0].version, 2);
    assert_eq!(kb.store().versions("constants").await.unwrap().len(), 2);
    kb.stop().await;
    cell.close().await.unwrap();
    kb_session.close().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_invalid_push_is_rejected_with_file_line_and_column_and_nothing_changes() {
    let dir = tempfile::tempdir().unwrap();
    let keys = keys("push-invalid");
    let (kb_session, endpoint) = listener().await;
    let kb = start_kb(&kb_session, &keys, &sqlite_url(dir.path())).await;
    let before = kb.current().await;
    let operator = connector(&endpoint).await;
    let client = KbClient::new(operator.clone(), keys.clone());
    let (broken, line) = inspect_part_broken();
    // A valid file pushed together with the broken one is rejected with it: all or nothing.
    let reply = client
        .push(&push_of(&[
            ("constants.xml", constants_v2()),
            ("inspect-part.xml", broken),
        ]))
        .await
        .unwrap();
    let errors = rejected(&reply);
    let e = errors
        .iter()
        .find(|e| e.message.contains("part-is-frobbed"))
        .unwrap_or_else(|| panic!("{errors:?}"));
    assert_eq!(e.file, "inspect-part.xml");
    assert_eq!(e.line, line);
    assert!(e.column > 0, "{e:?}");
    // The previous versions stay live and stored alone.
    assert_eq!(kb.current().await.hash, before.hash);
    assert_eq!(kb.store().versions("constants").await.unwrap().len(), 1);
    assert!(
        kb.store()
            .versions("inspect-part")
            .await
            .unwrap()
            .is_empty()
    );
    let listed = client.list().await.unwrap();
    assert_eq!(
        listed
            .iter()
            .find(|d| d.name == "constants")
            .unwrap()
            .version,
        1
    );
    assert!(listed.iter().all(|d| d.name != "inspect-part"));
    // A file that is not XML at all is located too.
    let reply = client
        .push(&push_of(&[("junk.xml", "<SkillDocument".to_string())]))
        .await
        .unwrap();
    assert_eq!(rejected(&reply)[0].file, "junk.xml");
    kb.stop().await;
    operator.close().await.unwrap();
    kb_session.close().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_late_joiner_gets_the_current_set_through_its_feed() {
    let dir = tempfile::tempdir().unwrap();
    let keys = keys("late-joiner");
    let (kb_session, endpoint) = listener().await;
    let kb = start_kb(&kb_session, &keys, &sqlite_url(dir.path())).await;
    let reply = kb
        .push(&push_of(&[
            ("constants.xml", constants_v2()),
            ("inspect-part.xml", shipped("extra/inspect-part.xml")),
        ]))
        .await;
    assert_eq!(accepted(&reply).len(), 2);
    // The cell connects after the push: it never saw the puts.
    let cell = connector(&endpoint).await;
    let mut feed = SkillFeed::start(&cell, &keys).await.unwrap();
    let set = within("the current set", feed.changed()).await.unwrap();
    assert_eq!(set.hash, kb.current().await.hash);
    assert_eq!(set.versions()["constants"], 2);
    assert_eq!(set.versions()["inspect-part"], 1);
    assert!(set.set.vision_action("inspect-part").is_some());
    let acks = kb_client::feed::acks("c1", &set, None, sql_store::now_ms());
    assert_eq!(acks.len(), set.documents.len());
    assert!(feed.latest().is_none(), "nothing newer has arrived");
    kb.stop().await;
    cell.close().await.unwrap();
    kb_session.close().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_restarted_kb_store_on_the_same_file_loses_nothing_and_the_feed_resyncs() {
    let dir = tempfile::tempdir().unwrap();
    let url = sqlite_url(dir.path());
    let keys = keys("restart");
    // The cell is the listener here, so it stays up while kb-store comes and goes.
    let (cell, endpoint) = listener().await;
    let mut feed = SkillFeed::start(&cell, &keys).await.unwrap();

    let kb_session = connector(&endpoint).await;
    let kb = start_kb(&kb_session, &keys, &url).await;
    let shipped_set = within("the shipped set", feed.changed()).await.unwrap();
    let reply = kb
        .push(&push_of(&[("constants.xml", constants_v2())]))
        .await;
    accepted(&reply);
    let pushed = within("version 2", feed.changed()).await.unwrap();
    assert_ne!(pushed.hash, shipped_set.hash);
    let store = kb.store().clone();
    kb.stop().await;
    store.close().await;
    kb_session.close().await.unwrap();

    // While kb-store is down the cell keeps the set it has.
    assert!(feed.latest().is_none());
    // A push while down: the second kb-store stores it, the feed picks it up via resync.
    let kb_session = connector(&endpoint).await;
    let store = Store::open(&url).await.unwrap();
    assert_eq!(store.versions("constants").await.unwrap().len(), 2);
    store.close().await;
    let kb = start_kb(&kb_session, &keys, &url).await;
    assert_eq!(
        kb.current().await.hash,
        pushed.hash,
        "nothing pushed before is lost"
    );
    let reply = kb
        .push(&push_of(&[(
            "inspect-part.xml",
            shipped("extra/inspect-part.xml"),
        )]))
        .await;
    accepted(&reply);
    let after = within("the set after restart", feed.changed())
        .await
        .unwrap();
    assert_eq!(after.versions()["constants"], 2);
    assert_eq!(after.versions()["inspect-part"], 1);
    kb.stop().await;
    kb_session.close().await.unwrap();
    cell.close().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_set_served_after_each_push_is_the_one_the_store_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let url = sqlite_url(dir.path());
    let keys = keys("push-served");
    let (kb_session, _endpoint) = listener().await;
    let kb = start_kb(&kb_session, &keys, &url).await;
    // constants v2, then the shipped text again as v3 (the same content as v1 under a new
    // version), then a new document.
    let pushes = [
        ("constants.xml", constants_v2()),
        ("constants.xml", shipped("constants.xml")),
        ("inspect-part.xml", shipped("extra/inspect-part.xml")),
    ];
    for (file, xml) in pushes {
        accepted(&kb.push(&push_of(&[(file, xml)])).await);
        let served = kb.current().await;
        let latest = kb.store().latest().await.unwrap();
        let read_back = VersionedSet::build(latest.iter().map(|s| s.to_msg())).unwrap();
        assert_eq!(served.documents, read_back.documents, "after {file}");
        assert_eq!(served.hash, read_back.hash, "after {file}");
        let parsed = |s: &VersionedSet| {
            s.set
                .documents()
                .iter()
                .map(|d| (**d).clone())
                .collect::<Vec<_>>()
        };
        assert_eq!(parsed(&served), parsed(&read_back), "after {file}");
    }
    let served = kb.current().await;
    assert_eq!(served.versions()["constants"], 3);
    assert_eq!(
        served.set.document("constants").unwrap().loc.file,
        "kb:constants@v3"
    );
    kb.stop().await;
    kb_session.close().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_delete_or_garbage_on_a_skill_key_is_ignored_and_the_feed_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    let keys = keys("delete-garbage");
    let (kb_session, endpoint) = listener().await;
    let kb = start_kb(&kb_session, &keys, &sqlite_url(dir.path())).await;
    let cell = connector(&endpoint).await;
    let mut feed = SkillFeed::start(&cell, &keys).await.unwrap();
    within("the shipped set", feed.changed()).await.unwrap();
    // A hostile (or confused) peer deletes a skill key and puts bytes that decode to nothing.
    let hostile = connector(&endpoint).await;
    let key = keys.skill("constants").unwrap();
    hostile.delete(&key).await.unwrap();
    hostile.put(&key, vec![0xff, 0x01, 0x02]).await.unwrap();
    let reply = kb
        .push(&push_of(&[("constants.xml", constants_v2())]))
        .await;
    assert_eq!(accepted(&reply)[0].version, 2);
    let next = within("version 2 after the delete", feed.changed())
        .await
        .unwrap();
    assert_eq!(next.versions()["constants"], 2);
    assert_eq!(next.hash, kb.current().await.hash);
    kb.stop().await;
    hostile.close().await.unwrap();
    cell.close().await.unwrap();
    kb_session.close().await.unwrap();
}

/// A push whose query finds no queryable (here: a token of `alive/kb` is up, kb-store is not
/// yet) is sent again until one answers, within the client's timeout, not refused at once.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_push_that_finds_no_queryable_yet_is_sent_again_until_kb_store_answers() {
    let dir = tempfile::tempdir().unwrap();
    let keys = keys("push-retry");
    let (kb_session, endpoint) = listener().await;
    let early = kb_session
        .liveliness()
        .declare_token(keys.alive_kb())
        .await
        .unwrap();
    let client_session = connector(&endpoint).await;
    let client = KbClient::new(client_session.clone(), keys.clone());
    let pushing = tokio::spawn(async move {
        client
            .push(&push_of(&[("constants.xml", constants_v2())]))
            .await
    });
    // Time for the push's first query to find the token and no queryable; without the retry
    // it ends then with no reply, and the unwrap below fails.
    tokio::time::sleep(std::time::Duration::from_millis(700)).await;
    let kb = start_kb(&kb_session, &keys, &sqlite_url(dir.path())).await;
    let reply = within("the push answered", pushing).await.unwrap().unwrap();
    assert_eq!(accepted(&reply)[0].version, 2);
    drop(early);
    kb.stop().await;
    client_session.close().await.unwrap();
    kb_session.close().await.unwrap();
}
