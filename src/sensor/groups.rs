//! Groups of alike obstacles: the entries the `llm` sensor lists and its
//! model answers for, never more than a bound of them, whatever the site's
//! size.
//!
//! Obstacles that share IFC class, family, room and kind are one entry with
//! their count: a storey of 259 walls of one type in 15 rooms is 15 entries,
//! not 259. A group of one is listed under its obstacle's own id, and a site
//! of at most [`MAX_UNGROUPED`] obstacles is listed one entry per obstacle,
//! as small sites always were. Past the bound, groups are folded in steps,
//! each taken only as far as the bound needs, smallest first: the rooms of
//! one type together, then the types of one IFC class, and last the smallest
//! groups into one catch-all entry, so the bound holds for any site.
//!
//! A group of several is keyed `g1`, `g2`, … in site order of its first
//! member, skipping any key an obstacle has as its id: a short key a small
//! model copies back exactly, where a readable one (`IfcWall×259`) invites
//! it to write its own count or class.

use std::collections::{HashMap, HashSet};
use std::hash::Hash;

use serde::Serialize;

use super::ObstacleBrief;
use crate::site::ObstacleKind;

/// Most entries a request lists by default: a request and its answer stay a
/// few hundred lines whatever the site's size.
pub const MAX_GROUPS: usize = 200;
/// A site of at most this many obstacles is listed one entry per obstacle:
/// grouping saves little there, and the paper's sites (15 and 7 obstacles,
/// most of them walls of one family) read as they always did.
pub const MAX_UNGROUPED: usize = 24;
/// Most member names a group's entry shows as examples.
pub const MAX_EXAMPLES: usize = 3;
/// Longest example name, characters; a longer one is cut, ending in `…`.
pub const MAX_EXAMPLE_CHARS: usize = 40;

/// One entry of a request: an obstacle, or a group of alike ones.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Group {
    /// The id the model answers it under: its obstacle's id for a group of
    /// one, else `g1`, `g2`, ….
    pub key: String,
    /// Its members, as indices into the obstacles it was made from, in site
    /// order; never empty.
    pub members: Vec<usize>,
}

/// A site's obstacles as entries: every obstacle in exactly one, entries in
/// site order of their first member.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Groups {
    entries: Vec<Group>,
}

/// What makes obstacles alike: IFC class, family, room and kind.
type Likeness<'a> = (Option<&'a str>, &'a str, Option<&'a str>, ObstacleKind);

/// A fold: which groups it puts together, by a likeness coarser than the
/// last (`None`: not folded at this step).
type Fold = for<'a> fn(&'a ObstacleBrief) -> Option<Likeness<'a>>;

/// The folds, in the order they are tried: the rooms of one type, then the
/// types of one IFC class (an obstacle with no class has no type to fold
/// with but its own family's).
const FOLDS: [Fold; 2] = [
    |o| Some((o.ifc_class.as_deref(), o.family.as_str(), None, o.kind)),
    |o| o.ifc_class.as_deref().map(|c| (Some(c), "", None, o.kind)),
];

impl Groups {
    /// `obstacles` in at most `max` entries (at least one entry, whatever
    /// `max`, when there are obstacles): alike obstacles grouped, and groups
    /// folded until the bound holds. Deterministic: the same obstacles in
    /// the same order give the same entries.
    ///
    /// ```
    /// use twinpath::sensor::ObstacleBrief;
    /// use twinpath::sensor::groups::Groups;
    ///
    /// let wall = |i: usize, room: &str| ObstacleBrief {
    ///     id: format!("w{i}"),
    ///     family: "Basic Wall".into(),
    ///     room: Some(room.into()),
    ///     ..Default::default()
    /// };
    /// let site: Vec<_> = (0..30).map(|i| wall(i, if i < 20 { "Hall" } else { "Office" })).collect();
    /// let groups = Groups::of(&site, 200);
    /// let keys: Vec<&str> = groups.entries().iter().map(|g| g.key.as_str()).collect();
    /// assert_eq!(keys, ["g1", "g2"]);
    /// assert_eq!(Groups::of(&site, 1).entries()[0].members.len(), 30);
    /// ```
    pub fn of(obstacles: &[ObstacleBrief], max: usize) -> Groups {
        let max = max.max(1);
        let mut groups: Vec<Vec<usize>> = if obstacles.len() <= MAX_UNGROUPED.min(max) {
            (0..obstacles.len()).map(|i| vec![i]).collect()
        } else {
            buckets(obstacles.iter().map(|o| {
                Some((
                    o.ifc_class.as_deref(),
                    o.family.as_str(),
                    o.room.as_deref(),
                    o.kind,
                ))
            }))
        };
        for fold in FOLDS {
            if groups.len() <= max {
                break;
            }
            fold_by(&mut groups, obstacles, max, fold);
        }
        catch_all(&mut groups, max);
        groups.sort_by_key(|g| g[0]);
        Groups {
            entries: keyed(groups, obstacles),
        }
    }

    /// The entries, in site order of their first member.
    pub fn entries(&self) -> &[Group] {
        &self.entries
    }

    /// How many entries there are.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether there are none (a site with no obstacles).
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The entry keyed `key`, ignoring case and surrounding space, as a
    /// model may write it.
    pub fn find(&self, key: &str) -> Option<&Group> {
        let key = key.trim().to_lowercase();
        self.entries.iter().find(|g| g.key.to_lowercase() == key)
    }

    /// What the model is told of each entry, one JSON object per entry: a
    /// group of one as its obstacle's brief; a group of several as its key,
    /// its `count`, the fields its members share, and at most
    /// [`MAX_EXAMPLES`] of their names when those differ.
    ///
    /// `obstacles` must be those the groups were made from.
    pub fn lines<'a>(
        &'a self,
        obstacles: &'a [ObstacleBrief],
    ) -> impl Iterator<Item = String> + 'a {
        self.entries.iter().map(move |g| {
            match g.members[..] {
                [one] => serde_json::to_string(&obstacles[one]),
                _ => serde_json::to_string(&Line::of(g, obstacles)),
            }
            .expect("a brief serialises")
        })
    }
}

/// The indices of the things `likeness` gives, bucketed: those with the
/// same likeness together, each with none alone; buckets in order of their
/// first member, members in order.
fn buckets<K: Hash + Eq>(likeness: impl Iterator<Item = Option<K>>) -> Vec<Vec<usize>> {
    let mut at: HashMap<K, usize> = HashMap::new();
    let mut buckets: Vec<Vec<usize>> = Vec::new();
    for (i, like) in likeness.enumerate() {
        let next = buckets.len();
        match like.map(|k| *at.entry(k).or_insert(next)) {
            Some(b) if b < next => buckets[b].push(i),
            _ => buckets.push(vec![i]),
        }
    }
    buckets
}

/// Folds the groups `fold` finds alike into one, a likeness at a time,
/// fewest members first, until at most `max` are left or none is left to
/// fold. A likeness is folded whole: an entry stands for every room of a
/// type or for one room, never for some of them.
fn fold_by(groups: &mut Vec<Vec<usize>>, obstacles: &[ObstacleBrief], max: usize, fold: Fold) {
    // Every member of a group shares what a fold compares (the folds only
    // grow coarser), so its first member speaks for it.
    let mut by = buckets(groups.iter().map(|g| fold(&obstacles[g[0]])));
    by.retain(|b| b.len() > 1);
    by.sort_by_key(|b| {
        (
            b.iter().map(|&g| groups[g].len()).sum::<usize>(),
            groups[b[0]][0],
        )
    });
    let mut left = groups.len();
    let mut gone = vec![false; groups.len()];
    for b in by {
        if left <= max {
            break;
        }
        let (into, rest) = b.split_first().expect("a fold has two groups or more");
        for &g in rest {
            let members = std::mem::take(&mut groups[g]);
            groups[*into].extend(members);
            gone[g] = true;
        }
        groups[*into].sort_unstable();
        left -= rest.len();
    }
    let mut i = 0;
    groups.retain(|_| {
        i += 1;
        !gone[i - 1]
    });
}

/// Keeps the `max - 1` largest groups and folds the rest into one, so that
/// at most `max` are left: the last resort, for sites of thousands of
/// things that share nothing.
fn catch_all(groups: &mut Vec<Vec<usize>>, max: usize) {
    if groups.len() <= max {
        return;
    }
    // Largest first, then in site order: the groups kept are those that
    // stand for the most obstacles.
    groups.sort_by_key(|g| (std::cmp::Reverse(g.len()), g[0]));
    let mut rest: Vec<usize> = groups.drain(max - 1..).flatten().collect();
    rest.sort_unstable();
    groups.push(rest);
}

/// `groups`, in site order, each with its key.
fn keyed(groups: Vec<Vec<usize>>, obstacles: &[ObstacleBrief]) -> Vec<Group> {
    let taken: HashSet<String> = obstacles.iter().map(|o| o.id.to_lowercase()).collect();
    let mut n = 0;
    groups
        .into_iter()
        .map(|members| {
            let key = match members[..] {
                [one] => obstacles[one].id.clone(),
                _ => loop {
                    n += 1;
                    let key = format!("g{n}");
                    if !taken.contains(&key) {
                        break key;
                    }
                },
            };
            Group { key, members }
        })
        .collect()
}

/// What the model is told of a group of several: the fields left out are
/// those its members do not share.
#[derive(Serialize)]
struct Line<'a> {
    id: &'a str,
    count: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    family: Option<&'a str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    name: Option<&'a str>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    examples: Vec<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    kind: Option<ObstacleKind>,
    #[serde(skip_serializing_if = "Option::is_none")]
    description: Option<&'a str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    ifc_class: Option<&'a str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    material: Option<&'a str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    room: Option<&'a str>,
}

impl<'a> Line<'a> {
    fn of(g: &'a Group, obstacles: &'a [ObstacleBrief]) -> Line<'a> {
        let members: Vec<&ObstacleBrief> = g.members.iter().map(|&i| &obstacles[i]).collect();
        let shared = |field: fn(&'a ObstacleBrief) -> Option<&'a str>| {
            let first = field(members[0])?;
            members[1..]
                .iter()
                .all(|&o| field(o) == Some(first))
                .then_some(first)
        };
        let name = shared(|o| Some(o.name.as_str()).filter(|n| !n.is_empty()));
        let mut examples: Vec<String> = Vec::new();
        if name.is_none() {
            let mut seen = HashSet::new();
            for o in &members {
                if examples.len() == MAX_EXAMPLES {
                    break;
                }
                if !o.name.is_empty() && seen.insert(o.name.as_str()) {
                    examples.push(cut(&o.name, MAX_EXAMPLE_CHARS));
                }
            }
        }
        let kind = members[0].kind;
        Line {
            id: &g.key,
            count: members.len(),
            family: shared(|o| Some(o.family.as_str()).filter(|f| !f.is_empty())),
            name,
            examples,
            kind: members.iter().all(|o| o.kind == kind).then_some(kind),
            description: shared(|o| o.description.as_deref()),
            ifc_class: shared(|o| o.ifc_class.as_deref()),
            material: shared(|o| o.material.as_deref()),
            room: shared(|o| o.room.as_deref()),
        }
    }
}

/// `text` cut to at most `max` characters, ending in `…` when cut.
fn cut(text: &str, max: usize) -> String {
    if text.chars().count() <= max {
        return text.to_string();
    }
    let kept: String = text.chars().take(max.saturating_sub(1)).collect();
    format!("{kept}…")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brief(id: String, class: Option<&str>, family: &str, room: Option<&str>) -> ObstacleBrief {
        ObstacleBrief {
            name: format!("{family} {id}"),
            id,
            family: family.into(),
            ifc_class: class.map(String::from),
            room: room.map(String::from),
            ..Default::default()
        }
    }

    /// A storey of `n` things over twelve rooms: six in ten walls of one
    /// type, then doors of three types (each in two rooms), windows, desks
    /// of four families (each in three rooms) and columns.
    fn storey(n: usize) -> Vec<ObstacleBrief> {
        let rooms: Vec<String> = (1..=12).map(|r| format!("Room {r}")).collect();
        (0..n)
            .map(|i| {
                let room = Some(rooms[i % rooms.len()].as_str());
                let (class, family) = match i % 10 {
                    0..=5 => (
                        "IfcWallStandardCase",
                        "Basic Wall:Generic - 200mm".to_string(),
                    ),
                    6 => ("IfcDoor", format!("Single-Flush:{}", i % 3)),
                    7 => ("IfcWindow", "Fixed:0915 x 1830mm".into()),
                    8 => ("IfcFurnishingElement", format!("Desk:{}", i % 8)),
                    _ => ("IfcColumn", "Concrete-Round-Column:450mm".into()),
                };
                brief(format!("e{i}"), Some(class), &family, room)
            })
            .collect()
    }

    /// Checks that every obstacle is in exactly one entry, each in site
    /// order, the entries in order of their first member.
    fn partition(groups: &Groups, n: usize) {
        let mut seen = vec![0; n];
        for g in groups.entries() {
            assert!(!g.members.is_empty());
            assert!(g.members.is_sorted(), "{g:?}");
            g.members.iter().for_each(|&m| seen[m] += 1);
        }
        assert!(seen.iter().all(|&s| s == 1), "every obstacle once");
        assert!(groups.entries().is_sorted_by_key(|g| g.members[0]));
    }

    #[test]
    fn a_small_site_is_listed_one_obstacle_an_entry_under_its_ids() {
        let site: Vec<ObstacleBrief> = (0..MAX_UNGROUPED)
            .map(|i| brief(format!("wall-{i}"), None, "Walls", None))
            .collect();
        let groups = Groups::of(&site, MAX_GROUPS);
        let keys: Vec<&str> = groups.entries().iter().map(|g| g.key.as_str()).collect();
        let ids: Vec<&str> = site.iter().map(|o| o.id.as_str()).collect();
        assert_eq!(keys, ids);
        // Each line is the obstacle's brief, as a small site was always sent.
        let lines: Vec<String> = groups.lines(&site).collect();
        assert_eq!(lines[3], serde_json::to_string(&site[3]).unwrap());
        // One more, and the walls are one entry.
        let mut more = site.clone();
        more.push(brief("ws-1".into(), None, "Workstations", None));
        let groups = Groups::of(&more, MAX_GROUPS);
        let keys: Vec<&str> = groups.entries().iter().map(|g| g.key.as_str()).collect();
        assert_eq!(keys, ["g1", "ws-1"]);
        assert_eq!(groups.entries()[0].members.len(), MAX_UNGROUPED);
    }

    #[test]
    fn alike_obstacles_are_one_entry_and_a_group_of_one_keeps_its_id() {
        let mut site = storey(100);
        site.push(brief("crane".into(), None, "Tower crane", None));
        let groups = Groups::of(&site, MAX_GROUPS);
        partition(&groups, site.len());
        let crane = groups
            .find("CRANE ")
            .expect("found ignoring case and space");
        assert_eq!(crane.members, [100]);
        // Every group of several shares class, family, room and kind.
        for g in groups.entries().iter().filter(|g| g.members.len() > 1) {
            assert!(g.key.starts_with('g'), "{}", g.key);
            let first = &site[g.members[0]];
            for &m in &g.members {
                let o = &site[m];
                assert_eq!(
                    (&o.ifc_class, &o.family, &o.room, o.kind),
                    (&first.ifc_class, &first.family, &first.room, first.kind)
                );
            }
        }
        // The walls of each room are one entry, in site order of their
        // first member: `g1` holds the first wall.
        let g1 = groups.find("g1").unwrap();
        assert_eq!(g1.members, [0, 12, 24, 60, 72, 84]);
    }

    #[test]
    fn a_group_line_says_its_count_what_its_members_share_and_a_few_names() {
        let site = storey(200);
        let groups = Groups::of(&site, MAX_GROUPS);
        let line: serde_json::Value =
            serde_json::from_str(&groups.lines(&site).next().unwrap()).unwrap();
        assert_eq!(
            line,
            serde_json::json!({
                "id": "g1", "count": 11, "family": "Basic Wall:Generic - 200mm",
                "examples": [
                    "Basic Wall:Generic - 200mm e0",
                    "Basic Wall:Generic - 200mm e12",
                    "Basic Wall:Generic - 200mm e24"
                ],
                "kind": "solid", "ifc_class": "IfcWallStandardCase", "room": "Room 1",
            })
        );
        // Long names are cut, and a name every member shares is given once.
        let long = "x".repeat(3 * MAX_EXAMPLE_CHARS);
        let mut site: Vec<ObstacleBrief> = (0..MAX_UNGROUPED + 1)
            .map(|i| brief(format!("{i}"), None, "Walls", None))
            .collect();
        site[0].name = long.clone();
        let groups = Groups::of(&site, MAX_GROUPS);
        let line: serde_json::Value =
            serde_json::from_str(&groups.lines(&site).next().unwrap()).unwrap();
        let first = line["examples"][0].as_str().unwrap();
        assert_eq!(first.chars().count(), MAX_EXAMPLE_CHARS);
        assert!(first.ends_with('…') && long.starts_with(first.trim_end_matches('…')));
        site.iter_mut().for_each(|o| o.name = "Basic Wall".into());
        let groups = Groups::of(&site, MAX_GROUPS);
        let line: serde_json::Value =
            serde_json::from_str(&groups.lines(&site).next().unwrap()).unwrap();
        assert_eq!(line["name"], "Basic Wall");
        assert!(line.get("examples").is_none());
    }

    #[test]
    fn past_the_bound_rooms_fold_first_then_types_then_a_catch_all() {
        let site = storey(1_200);
        // Walls, windows and columns room by room (12, 6, 6), door types
        // (3 × 2 rooms) and desk families (4 × 3 rooms).
        assert_eq!(Groups::of(&site, MAX_GROUPS).len(), 42);
        // Past the bound, the types are folded over their rooms, fewest
        // members first, and only as far as the bound needs: the desks of
        // one family first, and the walls, the most members, keep their
        // rooms longest.
        let groups = Groups::of(&site, 40);
        assert_eq!(groups.len(), 40);
        partition(&groups, site.len());
        let walls = |g: &Groups| {
            g.entries()
                .iter()
                .filter(|e| site[e.members[0]].family.starts_with("Basic Wall"))
                .count()
        };
        assert_eq!(walls(&groups), 12);
        // Every type over all its rooms: 1 wall, 3 door, 1 window, 4 desk
        // and 1 column entry.
        let groups = Groups::of(&site, 14);
        assert_eq!((groups.len(), walls(&groups)), (10, 1));
        // A folded entry says what its members share, and no room.
        let line: serde_json::Value =
            serde_json::from_str(&groups.lines(&site).next().unwrap()).unwrap();
        assert_eq!(
            (&line["count"], &line["family"]),
            (
                &serde_json::json!(720),
                &serde_json::json!("Basic Wall:Generic - 200mm")
            )
        );
        assert!(line.get("room").is_none(), "{line}");
        // Then the types of one class: one entry per class.
        let groups = Groups::of(&site, 7);
        assert_eq!(groups.len(), 5);
        partition(&groups, site.len());
        // Past every fold, a catch-all beside the largest groups.
        let groups = Groups::of(&site, 3);
        partition(&groups, site.len());
        let sizes: Vec<usize> = groups.entries().iter().map(|g| g.members.len()).collect();
        assert_eq!(sizes, [720, 120, 360]);
    }

    #[test]
    fn the_bound_holds_for_five_thousand_mixed_or_all_distinct_obstacles() {
        let mixed = storey(5_000);
        let distinct: Vec<ObstacleBrief> = (0..5_000)
            .map(|i| brief(format!("o{i}"), None, &format!("Family {i}"), None))
            .collect();
        let classed: Vec<ObstacleBrief> = (0..5_000)
            .map(|i| {
                let class = format!("IfcClass{}", i % 300);
                brief(format!("o{i}"), Some(&class), &format!("F{i}"), Some("R"))
            })
            .collect();
        for site in [&mixed, &distinct, &classed] {
            for max in [1, 2, 7, 40, MAX_GROUPS, 5_000] {
                let groups = Groups::of(site, max);
                assert!(groups.len() <= max, "{} entries for {max}", groups.len());
                partition(&groups, site.len());
                let lines: usize = groups.lines(site).map(|l| l.len()).sum();
                assert!(lines < 400 * max.min(5_000), "{lines} bytes for {max}");
            }
        }
        assert_eq!(Groups::of(&distinct, MAX_GROUPS).len(), MAX_GROUPS);
        assert_eq!(Groups::of(&distinct, 1).entries()[0].members.len(), 5_000);
    }

    #[test]
    fn grouping_is_deterministic_and_keys_are_never_an_obstacles_id() {
        let mut site = storey(600);
        site[1].id = "G1".into();
        site[2].id = "g3".into();
        let groups = Groups::of(&site, MAX_GROUPS);
        assert_eq!(groups, Groups::of(&site, MAX_GROUPS));
        let keys: Vec<&str> = groups.entries().iter().map(|g| g.key.as_str()).collect();
        assert_eq!(&keys[..3], ["g2", "g4", "g5"], "g1 and g3 are ids");
        let unique: HashSet<String> = keys.iter().map(|k| k.to_lowercase()).collect();
        assert_eq!(unique.len(), keys.len());
        assert_eq!(Groups::of(&[], MAX_GROUPS).len(), 0);
    }
}
