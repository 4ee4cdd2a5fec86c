//! The execution world model survives a trip through a real database: NIST's Init1 workstation
//! is written into SQL tables generated from the ontology and read back unchanged.

use cell_agent::world_model::WorldModel;
use ontology::workstation::Workstation;

fn init1() -> Workstation {
    let path =
        test_peers::nist("xml/kittingWorkstation/xmlInstanceFiles/kittingInstancesInit1.xml");
    ontology::workstation::load_file(&path).expect("NIST Init1 loads")
}

/// Poses go through SQL as doubles; compare them within 1e-9 and everything else exactly.
fn assert_same(a: &Workstation, b: &Workstation) {
    assert_eq!(a.name, b.name);
    assert_eq!(a.units, b.units);
    assert_eq!(a.skus, b.skus);
    assert_eq!(a.kit_designs.len(), b.kit_designs.len());
    assert_eq!(
        a.objects.keys().collect::<Vec<_>>(),
        b.objects.keys().collect::<Vec<_>>()
    );
    for (name, oa) in &a.objects {
        let ob = &b.objects[name];
        assert_eq!(oa.class, ob.class, "{name}");
        assert_eq!(oa.sku, ob.sku, "{name}");
        assert_eq!(oa.shape, ob.shape, "{name}");
        assert_eq!(oa.properties, ob.properties, "{name}");
        let d = oa.world_pose.inverse() * ob.world_pose;
        assert!(d.translation.vector.norm() < 1e-9, "{name} moved");
        assert!(d.rotation.angle() < 1e-9, "{name} turned");
    }
}

async fn round_trip(url: &str) {
    let original = init1();
    let model = WorldModel::open(url).await.expect("open world model");
    model.create_schema().await.expect("create schema");
    model.load(&original).await.expect("load Init1");
    // Loading twice replaces rather than duplicates.
    model.load(&original).await.expect("load Init1 again");
    let back = model.read_workstation().await.expect("read back");
    assert_same(&original, &back);
}

#[tokio::test]
async fn init1_round_trips_through_a_sqlite_file() {
    let dir = tempfile::tempdir().unwrap();
    let url = format!("sqlite://{}", dir.path().join("cell.sqlite").display());
    round_trip(&url).await;
    // A fresh connection to the same file sees the same model.
    let again = WorldModel::open(&url).await.unwrap();
    assert_same(&init1(), &again.read_workstation().await.unwrap());
}

#[tokio::test]
async fn init1_round_trips_through_postgresql() {
    let server = test_peers::postgres::PgServer::start();
    round_trip(&server.url()).await;
}
