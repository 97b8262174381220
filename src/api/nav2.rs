//! `GET /v1/sessions/{id}/nav2/map.yaml`, `.../map.pgm` and `.../costmap.pgm`:
//! the session's grid as a Nav2 map, and its cost field as a costmap image.
//! The images are made on the work pool within the session's share, once the
//! memory budget holds their estimate ([`crate::work::budget::MAP_CELL_BYTES`] a cell).
//! Each carries an entity tag ([`super::etag`]).

use std::sync::Arc;

use axum::extract::{Path, State};

use super::AppState;
use super::error::ApiError;
use super::etag::Tagged;
use super::extract::SessionTwin;
use crate::formats::nav2;
use crate::grid::Occupancy;
use crate::twin::Twin;

/// `GET .../nav2/map.yaml`: the map server's YAML, naming `map.pgm`.
pub async fn map_yaml(SessionTwin(twin, _): SessionTwin) -> Tagged {
    let yaml = nav2::map_yaml(twin.grid(), "map.pgm");
    Tagged::new("application/yaml", yaml.into_bytes())
}

/// `GET .../nav2/map.pgm`: the trinary image of the cells the solid
/// footprints cover (no robot radius: Nav2 inflates for its robot).
pub async fn map_pgm(
    State(state): State<Arc<AppState>>,
    Path(id): Path<String>,
    SessionTwin(twin, _): SessionTwin,
) -> Result<Tagged, ApiError> {
    pgm(&state, &id, twin, |twin| {
        let covered = Occupancy::footprints(twin.grid(), twin.site());
        nav2::occupancy_pgm(twin.grid(), &covered)
    })
    .await
}

/// `GET .../nav2/costmap.pgm`: the cost field on Nav2's 0–254 scale.
pub async fn costmap_pgm(
    State(state): State<Arc<AppState>>,
    Path(id): Path<String>,
    SessionTwin(twin, _): SessionTwin,
) -> Result<Tagged, ApiError> {
    pgm(&state, &id, twin, |twin| {
        nav2::costmap_pgm(twin.grid(), twin.occupancy(), twin.field().potential())
    })
    .await
}

/// The PGM `make` draws of `twin`, as a response.
async fn pgm(
    state: &AppState,
    id: &str,
    twin: Arc<Twin>,
    make: impl FnOnce(&Twin) -> Vec<u8> + Send + 'static,
) -> Result<Tagged, ApiError> {
    let bytes = twin.grid().len() as u64 * crate::work::budget::MAP_CELL_BYTES;
    state
        .render(id, bytes, move |_| {
            Tagged::new("image/x-portable-graymap", make(&twin))
        })
        .await
}
